import math

import numpy as np
import pytest

from hmp.options import FeatureConfig, FeatureMap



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
    fm = FeatureMap(FeatureConfig(names=("other_lon", "other_lat", "other_vlon", "other_vlat")))
    # host heading north (+y); other 20 m ahead, 3.5 m to its left (-x), oncoming at 6 m/s
    s = state((100.0, 50.0, math.pi / 2, 5.0), (96.5, 70.0, -math.pi / 2, 6.0))
    np.testing.assert_allclose(fm.one(s), [2.0, 0.35, (-6.0 - 5.0) / 5.0, 0.0], atol=1e-5)


def test_clip_is_radial():
    fm = FeatureMap(FeatureConfig(names=("other_lon", "other_lat"), rel_pos_clip_m=50.0))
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


def test_a_feature_dict_of_an_earlier_version_loads_and_a_removed_variant_is_refused():
    """The fade and the situation position left the core (issue 29): a saved dict with them off loads as
    today's map; one with them on is refused, naming the commit whose code runs it."""
    from hmp.config import RETIRED_VARIANTS_COMMIT

    today = FeatureMap(FeatureConfig()).to_dict()
    old = {**today, "rel_fade_start_m": None, "rel_fade_end_m": None, "position_off_within_m": None,
           "position_on_beyond_m": None}
    s = state((0, 0, 0, 5.0), (0.0, 40.0, math.pi, 6.0))
    np.testing.assert_array_equal(FeatureMap.from_dict(old).one(s), FeatureMap(FeatureConfig()).one(s))
    for key in ("rel_fade_start_m", "position_off_within_m"):
        with pytest.raises(ValueError, match=rf"^features\.{key} = 20\.0: .*commit {RETIRED_VARIANTS_COMMIT}"):
            FeatureMap.from_dict({**old, key: 20.0})
