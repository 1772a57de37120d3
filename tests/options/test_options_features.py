import math

import numpy as np
import pytest

from hmp.options import FeatureConfig, FeatureMap

NO_FADE = {"rel_fade_start_m": None, "rel_fade_end_m": None}


def state(host=(0.0, 0.0, 0.0, 5.0), other=None):
    x, y, yaw, v = host
    if other is None:  # the env's virtual vehicle: 100 m ahead, same yaw and speed
        other = (x + 100 * math.cos(yaw), y + 100 * math.sin(yaw), yaw, v)
    return np.array([*host, *other], dtype=np.float32)


def test_virtual_vehicle_reads_far_ahead_and_still():
    fm = FeatureMap(FeatureConfig(names=("other_lon", "other_lat", "other_vlon", "other_vlat", "other_dist")))
    for yaw in (0.0, 1.0, -2.5):
        f = fm.one(state((10.0, -4.0, yaw, 4.0)))
        np.testing.assert_allclose(f, [5.0, 0.0, 0.0, 0.0, 5.0], atol=1e-5)


def test_relative_position_in_host_frame():
    fm = FeatureMap(FeatureConfig(names=("other_lon", "other_lat", "other_vlon", "other_vlat"), **NO_FADE))
    # host heading north (+y); other 20 m ahead, 3.5 m to its left (-x), oncoming at 6 m/s
    s = state((100.0, 50.0, math.pi / 2, 5.0), (96.5, 70.0, -math.pi / 2, 6.0))
    np.testing.assert_allclose(fm.one(s), [2.0, 0.35, (-6.0 - 5.0) / 5.0, 0.0], atol=1e-5)


def test_clip_is_radial():
    fm = FeatureMap(FeatureConfig(names=("other_lon", "other_lat"), rel_pos_clip_m=50.0, **NO_FADE))
    f = fm.one(state((0, 0, 0, 0), (60.0, 80.0, 0, 0)))  # 100 m away at 53 deg
    np.testing.assert_allclose(f, [3.0, 4.0], atol=1e-6)


def test_one_matches_vectorised():
    rng = np.random.default_rng(0)
    fm = FeatureMap(FeatureConfig(names=tuple(__import__("hmp.options.features", fromlist=["FEATURES"]).FEATURES)))
    S = rng.normal(size=(50, 8)) * [50, 50, 3, 5, 50, 50, 3, 5]
    F = fm(S)
    assert F.shape == (50, fm.dim)
    np.testing.assert_allclose(np.stack([fm.one(s) for s in S]), F, atol=1e-9)
    np.testing.assert_allclose(fm(S[0]), F[0])


def test_bad_config_is_an_error():
    with pytest.raises(ValueError, match="unknown feature"):
        FeatureConfig(names=("host_x", "speed"))
    with pytest.raises(ValueError):
        FeatureConfig(pos_scale_m=0.0)


def test_round_trip():
    fm = FeatureMap(FeatureConfig(pos_scale_m=7.0))
    fm2 = FeatureMap.from_dict(fm.to_dict())
    assert fm2.config == fm.config


def test_fade_far_vehicle_reads_as_nothing_near_and_blends_linearly():
    names = ("other_lon", "other_lat", "other_dist", "other_vlon", "other_vlat", "other_cos_dyaw", "other_sin_dyaw")
    fm = FeatureMap(FeatureConfig(names=names, rel_fade_start_m=20.0, rel_fade_end_m=35.0))
    nothing = fm.one(state((0.0, 0.0, 0.0, 5.0)))
    np.testing.assert_allclose(nothing, [5.0, 0.0, 5.0, 0.0, 0.0, 1.0, 0.0], atol=1e-6)
    # oncoming vehicle 40 m to the left: beyond the fade, identical to the virtual vehicle
    np.testing.assert_allclose(fm.one(state((0, 0, 0, 5.0), (0.0, 40.0, math.pi, 6.0))), nothing, atol=1e-6)
    # 10 m ahead, oncoming at 6 m/s: not faded at all
    near = fm.one(state((0, 0, 0, 5.0), (10.0, 0.0, math.pi, 6.0)))
    np.testing.assert_allclose(near, [1.0, 0.0, 1.0, -11.0 / 5.0, 0.0, -1.0, 0.0], atol=1e-5)
    # 27.5 m ahead (half-way through the fade), oncoming: the mean of real and "nothing near"
    half = fm.one(state((0, 0, 0, 5.0), (27.5, 0.0, math.pi, 6.0)))
    real = [2.75, 0.0, 2.75, -11.0 / 5.0, 0.0, -1.0, 0.0]
    np.testing.assert_allclose(half, 0.5 * np.array(real) + 0.5 * nothing, atol=1e-5)
    S = np.stack([state((0, 0, 0, 5.0), (d, 1.0, math.pi, 6.0)) for d in (5.0, 22.0, 30.0, 34.9, 35.0, 60.0)])
    np.testing.assert_allclose(fm(S), np.stack([fm.one(x) for x in S]), atol=1e-9)


def test_fade_is_off_by_default_and_for_dicts_without_its_keys():
    assert FeatureConfig().rel_fade_end_m is None
    faded = FeatureMap(FeatureConfig(rel_fade_start_m=20.0, rel_fade_end_m=35.0))
    d = faded.to_dict()
    assert FeatureMap.from_dict(d).config == faded.config
    del d["rel_fade_start_m"], d["rel_fade_end_m"]
    old = FeatureMap.from_dict(d)
    assert old.config.rel_fade_end_m is None
    s = state((0, 0, 0, 5.0), (0.0, 40.0, math.pi, 6.0))
    assert not np.allclose(old.one(s), faded.one(s))
    np.testing.assert_array_equal(old.one(s), FeatureMap(FeatureConfig()).one(s))
    np.testing.assert_allclose(old(s[None])[0], old.one(s))
    with pytest.raises(ValueError):
        FeatureConfig(rel_fade_start_m=30.0, rel_fade_end_m=20.0)
    with pytest.raises(ValueError):
        FeatureConfig(rel_fade_start_m=30.0, rel_fade_end_m=60.0)  # beyond the 50 m clip
    with pytest.raises(ValueError, match="both"):
        FeatureConfig(rel_fade_start_m=30.0)


def test_situation_position_hides_where_the_host_is_while_a_vehicle_is_near():
    fm = FeatureMap(FeatureConfig(names=("host_x", "host_y", "other_lon"), position_off_within_m=20.0,
                                  position_on_beyond_m=40.0))
    # no vehicle near (the virtual one 100 m ahead): the true position, 30 m east and 10 m north
    np.testing.assert_allclose(fm.one(state((30.0, 10.0, 0.0, 5.0))), [3.0, 1.0, 5.0], atol=1e-6)
    # a vehicle 10 m ahead, at two places on the route: the same features
    a = fm.one(state((30.0, 10.0, 0.0, 5.0), (40.0, 10.0, 0.0, 5.0)))
    b = fm.one(state((-50.0, 0.0, 0.0, 5.0), (-40.0, 0.0, 0.0, 5.0)))
    np.testing.assert_allclose(a, [0.0, 0.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(b, a, atol=1e-6)
    # 30 m ahead, half-way: half the position
    np.testing.assert_allclose(fm.one(state((30.0, 10.0, 0.0, 5.0), (60.0, 10.0, 0.0, 5.0))), [1.5, 0.5, 3.0], atol=1e-6)
    S = np.stack([state((30.0, 10.0, 0.0, 5.0), (30.0 + d, 10.0, 0.0, 5.0)) for d in (5.0, 20.0, 25.0, 39.9, 40.0, 90.0)])
    np.testing.assert_allclose(fm(S), np.stack([fm.one(x) for x in S]), atol=1e-9)
    d = fm.to_dict()
    assert FeatureMap.from_dict(d).config == fm.config
    del d["position_off_within_m"], d["position_on_beyond_m"]
    assert FeatureMap.from_dict(d).config.position_on_beyond_m is None  # older dicts: off


def test_situation_position_needs_both_distances_in_order():
    for kw in ({"position_off_within_m": 20.0}, {"position_off_within_m": 40.0, "position_on_beyond_m": 20.0}):
        with pytest.raises(ValueError, match="position_"):
            FeatureConfig(**kw)
