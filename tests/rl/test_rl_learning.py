"""Learning checks on tiny problems with fixed seeds: the learners must really learn, in seconds."""

import numpy as np

from hmp.rl import DDPG, DDQN, TD3, DDPGConfig, DDQNConfig, LinearSchedule, ReplayBuffer, TD3Config

# ---------------------------------------------------------------- DDPG: reach a target on a line
TARGET = 0.5
STEP = 0.2  # x' = clip(x + STEP * a, -1, 1)
HORIZON = 20  # steps per episode (a time-out: terminated stays False)
STARTS = [-1.0, -0.6, 0.0, 0.3, 0.8, 1.0]


def _reach_step(x: float, a: float) -> tuple[float, float]:
    x2 = float(np.clip(x + STEP * a, -1.0, 1.0))
    return x2, -abs(x2 - TARGET)


def _reach_rollout(agent: DDPG | TD3, x0: float) -> float:
    x = x0
    for _ in range(HORIZON):
        x, _ = _reach_step(x, float(agent.act(np.array([x], np.float32))[0]))
    return x


def _train_to_reach(agent: DDPG | TD3, explore) -> None:
    """1,500 seeded steps of the reach task, one update each; ``explore(x, t, rng)`` is the exploring action."""
    buf = ReplayBuffer(10_000, 1, 1, seed=0)
    rng = np.random.default_rng(0)
    t = 0
    while t < 1_500:
        x = rng.uniform(-1, 1)
        for _ in range(HORIZON):
            a = explore(x, t, rng)
            x2, r = _reach_step(x, float(a[0]))
            buf.add(np.array([x]), a, r, np.array([x2]), False)
            agent.train_from(buf)
            x, t = x2, t + 1


def test_ddpg_learns_to_reach_a_target():
    cfg = DDPGConfig(actor_hidden=(64, 64), critic_hidden=(64, 64), actor_lr=1e-3, critic_lr=1e-3,
                     gamma=0.9, tau=0.01, learning_starts=200)
    agent = DDPG(1, 1, cfg, obs_low=np.array([-1.0]), obs_high=np.array([1.0]), seed=0)
    untrained = np.array([_reach_rollout(agent, x0) for x0 in STARTS])
    assert np.sum(np.abs(untrained - TARGET) < 0.1) <= 1  # the task is not solved by doing nothing
    eps = LinearSchedule(1.0, 0.1, 900)
    _train_to_reach(agent, lambda x, t, rng: agent.act(np.array([x], np.float32), epsilon=eps(t), rng=rng))
    finals = np.array([_reach_rollout(agent, x0) for x0 in STARTS])
    assert np.all(np.abs(finals - TARGET) < 0.1), finals


def test_td3_learns_to_reach_a_target():
    """The same task with TD3's exploration: uniform actions until learning starts, then Gaussian noise."""
    cfg = TD3Config(actor_hidden=(64, 64), critic_hidden=(64, 64), actor_lr=1e-3, critic_lr=1e-3,
                    gamma=0.9, tau=0.01, learning_starts=200)
    agent = TD3(1, 1, cfg, obs_low=np.array([-1.0]), obs_high=np.array([1.0]), seed=0)
    untrained = np.array([_reach_rollout(agent, x0) for x0 in STARTS])
    assert np.sum(np.abs(untrained - TARGET) < 0.1) <= 1
    _train_to_reach(agent, lambda x, t, rng: (rng.uniform(-1, 1, 1).astype(np.float32) if t < cfg.learning_starts
                                              else agent.act(np.array([x], np.float32), noise_std=0.2, rng=rng)))
    finals = np.array([_reach_rollout(agent, x0) for x0 in STARTS])
    assert np.all(np.abs(finals - TARGET) < 0.1), finals


# ---------------------------------------------------------------- DDQN: chain SMDP
# States 0 .. 5, 5 is the terminal goal (reward 1 on arrival). Options: LEFT and RIGHT move one cell in
# one step; SLOW moves one cell right in k = 3 steps (waits twice) and is unavailable in state 2.
# With gamma = 0.9: Q(s, RIGHT) = gamma**(4 - s) and Q(s, SLOW) = gamma**3 * V(s + 1) = gamma**(6 - s),
# so ranking RIGHT above SLOW needs the gamma**k discount of the SMDP target.
N_STATES = 6
LEFT, RIGHT, SLOW = 0, 1, 2
SLOW_K = 3


def _one_hot(s: int) -> np.ndarray:
    v = np.zeros(N_STATES, np.float32)
    v[s] = 1.0
    return v


def _mask(s: int) -> np.ndarray:
    return np.array([True, True, s != 2])


def test_ddqn_learns_chain_smdp_goes_right_everywhere():
    gamma = 0.9
    cfg = DDQNConfig(hidden=(32, 32), lr=1e-3, gamma=gamma, tau=0.01, learning_starts=64)
    agent = DDQN(N_STATES, 3, cfg, seed=0)
    buf = ReplayBuffer(5_000, N_STATES, discrete=True, mask_dim=3, seed=0)
    rng = np.random.default_rng(0)
    eps = LinearSchedule(1.0, 0.1, 1_000)
    t = 0
    while t < 2_000:
        s = int(rng.integers(0, N_STATES - 1))
        for _ in range(15):
            o = agent.act(_one_hot(s), mask=_mask(s), epsilon=eps(t), rng=rng)
            assert o != SLOW or s != 2
            s2 = max(s - 1, 0) if o == LEFT else s + 1
            k = SLOW_K if o == SLOW else 1
            done = s2 == N_STATES - 1
            r = gamma ** (k - 1) if done else 0.0  # sum_i gamma**i r_i, the reward comes on the last step
            buf.add(_one_hot(s), o, r, _one_hot(s2), done, k=k, next_mask=_mask(s2))
            agent.train_from(buf)
            s, t = s2, t + 1
            if done:
                break
    q = agent.q_values_batch(np.eye(N_STATES, dtype=np.float32)[:-1])
    assert np.all(q.argmax(axis=1) == RIGHT), q
    s = np.arange(5)
    np.testing.assert_allclose(q[:, RIGHT], gamma ** (4 - s), atol=0.05)
    np.testing.assert_allclose(q[[0, 1, 3, 4], SLOW], gamma ** (6 - s[[0, 1, 3, 4]]), atol=0.05)
    assert all(agent.act(_one_hot(i), mask=_mask(i)) == RIGHT for i in range(5))
