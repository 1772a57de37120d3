"""ReplayBuffer: ring order, vectorised writes across the wrap, sampling, checkpoints, mask growth."""

import numpy as np
import pytest

from hmp.rl.buffer import ReplayBuffer, as_tensors


def _row(i: int, obs_dim: int = 2):
    """Transition i: every field encodes i so rows can be identified after shuffling."""
    obs = np.full(obs_dim, i, dtype=np.float32)
    return obs, float(i) / 10, float(i), obs + 100, i % 2 == 0, i + 1


def test_wrap_around_keeps_newest_in_order():
    buf = ReplayBuffer(5, obs_dim=2, action_dim=1)
    for i in range(7):
        obs, a, r, nobs, term, k = _row(i)
        buf.add(obs, a, r, nobs, term, k)
    assert len(buf) == 5 and buf.full and buf.pos == 2
    # Physical layout: rows 5, 6 overwrote slots 0, 1.
    np.testing.assert_array_equal(buf.reward, [5, 6, 2, 3, 4])
    b = buf.ordered()
    np.testing.assert_array_equal(b.reward, [2, 3, 4, 5, 6])
    np.testing.assert_array_equal(b.obs, np.repeat(np.arange(2, 7, dtype=np.float32)[:, None], 2, axis=1))
    np.testing.assert_array_equal(b.next_obs, b.obs + 100)
    np.testing.assert_allclose(b.action[:, 0], np.arange(2, 7) / 10)
    np.testing.assert_array_equal(b.terminated, [True, False, True, False, True])
    np.testing.assert_array_equal(b.k, [3, 4, 5, 6, 7])
    assert b.obs.dtype == np.float32 and b.action.dtype == np.float32 and b.reward.dtype == np.float32
    assert b.terminated.dtype == bool and b.k.dtype == np.int32 and b.next_mask is None


def _columns(ids, obs_dim=2):
    ids = np.asarray(ids)
    obs = np.repeat(ids[:, None].astype(np.float32), obs_dim, axis=1)
    return obs, ids[:, None] / 10, ids.astype(float), obs + 100, ids % 2 == 0, ids + 1


def test_add_batch_across_wrap_matches_repeated_add():
    one, many = ReplayBuffer(5, 2), ReplayBuffer(5, 2)
    for i in range(3):
        one.add(*_row(i))
    many.add_batch(*_columns(range(3)))
    for i in range(3, 7):  # crosses the end of the ring
        one.add(*_row(i))
    many.add_batch(*_columns(range(3, 7)))
    assert many.pos == one.pos == 2 and len(many) == 5
    for a, b in zip(one.ordered(), many.ordered()):
        if a is not None:
            np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(many.ordered().reward, [2, 3, 4, 5, 6])

    # A batch longer than the capacity keeps its last `capacity` rows.
    big = ReplayBuffer(5, 2)
    big.add(*_row(100))
    big.add_batch(*_columns(range(12)))
    np.testing.assert_array_equal(big.ordered().reward, [7, 8, 9, 10, 11])
    ref = ReplayBuffer(5, 2)
    ref.add(*_row(100))
    for i in range(12):
        ref.add(*_row(i))
    assert big.pos == ref.pos
    np.testing.assert_array_equal(big.reward, ref.reward)


def test_add_batch_scalar_k_and_discrete_masks():
    buf = ReplayBuffer(4, 3, discrete=True, mask_dim=2)
    buf.add_batch(np.zeros((3, 3)), [0, 1, 1], [1, 2, 3], np.ones((3, 3)), [False, False, True], k=4,
                  next_mask=[[True, False], [False, True], [True, True]])
    buf.add(np.zeros(3), 1, 0.0, np.ones(3), False)  # no mask given: all available
    b = buf.ordered()
    np.testing.assert_array_equal(b.k, [4, 4, 4, 1])
    assert b.action.dtype == np.int64 and b.action.shape == (4,)
    np.testing.assert_array_equal(b.next_mask, [[1, 0], [0, 1], [1, 1], [1, 1]])
    with pytest.raises(ValueError):
        buf.add(np.zeros(3), 0, 0.0, np.ones(3), False, next_mask=[True, False, True])


def test_sample_only_returns_stored_rows():
    buf = ReplayBuffer(100, 2)
    buf.add_batch(*_columns(range(10, 17)))  # 7 of 100 rows filled
    rng = np.random.default_rng(0)
    b = buf.sample(500, rng=rng)
    assert set(np.unique(b.reward)) == set(range(10, 17))  # all stored rows, nothing else (no zeros)
    # Rows stay consistent: every field of a sampled row belongs to the same transition.
    np.testing.assert_array_equal(b.obs[:, 0], b.reward)
    np.testing.assert_array_equal(b.k, b.reward.astype(int) + 1)
    np.testing.assert_array_equal(b.terminated, b.reward.astype(int) % 2 == 0)
    assert b.obs.shape == (500, 2) and b.action.shape == (500, 1)
    t = as_tensors(b)
    assert t.obs.shape == (500, 2) and t.terminated.dtype.is_floating_point is False
    with pytest.raises(ValueError):
        ReplayBuffer(3, 2).sample(1)


def test_sample_is_reproducible_with_seed():
    a, b = ReplayBuffer(50, 2, seed=3), ReplayBuffer(50, 2, seed=3)
    for buf in (a, b):
        buf.add_batch(*_columns(range(40)))
    np.testing.assert_array_equal(a.sample(16).reward, b.sample(16).reward)


def test_state_dict_round_trip_through_npz(tmp_path):
    buf = ReplayBuffer(5, 2, discrete=True, mask_dim=3, seed=1)
    for i in range(7):
        obs, _, r, nobs, term, k = _row(i)
        buf.add(obs, i % 3, r, nobs, term, k, next_mask=np.arange(3) <= i % 3)
    buf.sample(4)  # advance the RNG
    path = tmp_path / "buf.npz"
    np.savez(path, **buf.state_dict())
    with np.load(path) as d:
        new = ReplayBuffer(5, 2, discrete=True, mask_dim=3)
        new.load_state_dict(d)
    assert (len(new), new.pos, new.full, new.mask_dim) == (5, 2, True, 3)
    for x, y in zip(buf.ordered(), new.ordered()):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(buf.sample(8).reward, new.sample(8).reward)  # same RNG stream

    with pytest.raises(ValueError):
        ReplayBuffer(6, 2, discrete=True, mask_dim=3).load_state_dict(buf.state_dict())


def test_grow_mask_keeps_old_columns_new_false():
    buf = ReplayBuffer(4, 1, discrete=True, mask_dim=2)
    buf.add(np.zeros(1), 0, 0.0, np.zeros(1), False, next_mask=[True, False])
    buf.add(np.zeros(1), 1, 0.0, np.zeros(1), False, next_mask=[False, True])
    buf.grow_mask(4)
    assert buf.mask_dim == 4
    np.testing.assert_array_equal(buf.ordered().next_mask, [[1, 0, 0, 0], [0, 1, 0, 0]])
    buf.add(np.zeros(1), 3, 0.0, np.zeros(1), False, next_mask=[False, False, False, True])
    np.testing.assert_array_equal(buf.ordered().next_mask[-1], [0, 0, 0, 1])
    with pytest.raises(ValueError):
        buf.grow_mask(3)
    with pytest.raises(ValueError):
        ReplayBuffer(4, 1).grow_mask(2)
