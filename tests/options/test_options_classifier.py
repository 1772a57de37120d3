import numpy as np
from sklearn.svm import OneClassSVM

from hmp.options import ClassifierConfig, FeatureConfig, FeatureMap, InitiationClassifier
from hmp.options.classifier import DecisionStack

FM = FeatureMap(FeatureConfig(names=("host_x", "host_y", "other_lon", "other_lat")))


def road_states(n, x0=0.0, x1=50.0, seed=0):
    """Stage-0-like states: host on y=0 heading +x, virtual vehicle 100 m ahead."""
    rng = np.random.default_rng(seed)
    S = np.zeros((n, 8), dtype=np.float32)
    S[:, 0] = rng.uniform(x0, x1, n)
    S[:, 1] = rng.normal(0, 0.2, n)
    S[:, 3] = 5.0
    S[:, 4] = S[:, 0] + 100.0
    S[:, 5] = S[:, 1]
    S[:, 7] = 5.0
    return S


def test_empty_contains_nothing_and_refit_on_nothing_is_a_no_op():
    c = InitiationClassifier(FM)
    S = road_states(10)
    assert not c.fitted and not c.contains(S[0])
    assert c.predict(S).tolist() == [False] * 10
    assert c.predict(np.zeros((0, 8))).shape == (0,)
    assert c.fit(np.zeros((0, 8))) is False and not c.fitted
    assert c.fit(np.full((3, 8), np.nan)) is False and not c.fitted  # no finite sample either
    c.fit(S)
    before = c.predict(road_states(200, -20, 70, seed=1))
    assert c.fit(np.zeros((0, 8))) is False  # zero positives: the set is kept, no crash
    np.testing.assert_array_equal(c.predict(road_states(200, -20, 70, seed=1)), before)


def test_one_sample_gives_a_ball():
    c = InitiationClassifier(FM, ClassifierConfig(ball_radius=0.5))
    s = road_states(1)[0]
    assert c.fit(s[None]) and c.mode == "ball"
    assert c.contains(s)
    near, far = s.copy(), s.copy()
    near[0] += 4.0  # 0.4 feature units (10 m per unit)
    near[4] += 4.0
    far[0] += 6.0
    far[4] += 6.0
    assert c.contains(near) and not c.contains(far)
    np.testing.assert_array_equal(c.predict(np.stack([s, near, far])), [True, True, False])


def test_identical_samples_give_a_ball():
    c = InitiationClassifier(FM)
    s = road_states(1)[0]
    assert c.fit(np.repeat(s[None], 50, axis=0)) and c.mode == "ball"
    assert c.contains(s)
    assert c.n_support == 1


def test_svm_covers_its_data_and_nothing_far():
    S = road_states(300)
    c = InitiationClassifier(FM, ClassifierConfig(nu=0.1, gamma=1.0, coverage=0.98))
    c.fit(S)
    assert c.mode == "svm"
    assert c.predict(S).mean() >= 0.98
    outside = road_states(50, 90, 120, seed=3)  # 40+ m past the data
    assert not c.predict(outside).any()
    vehicle_near = S[:50].copy()  # same positions, a real vehicle 15 m ahead
    vehicle_near[:, 4] = vehicle_near[:, 0] + 15.0
    vehicle_near[:, 7] = 0.0
    assert not c.predict(vehicle_near).any()


def test_numpy_decision_matches_sklearn_and_fast_path():
    S = road_states(200)
    cfg = ClassifierConfig(nu=0.2, gamma=0.7, coverage=0.0)  # coverage 0: threshold stays 0
    c = InitiationClassifier(FM, cfg)
    c.fit(S)
    ref = OneClassSVM(kernel="rbf", nu=0.2, gamma=0.7, tol=cfg.tol).fit(FM(S))
    Q = road_states(100, -10, 60, seed=5)
    np.testing.assert_allclose(c.decision_function(Q), ref.decision_function(FM(Q)), atol=1e-8)
    assert [c.contains(q) for q in Q] == c.predict(Q).tolist()


def test_state_dict_round_trip():
    c = InitiationClassifier(FM)
    c.fit(road_states(300))
    c2 = InitiationClassifier(FM)
    c2.load_state_dict(c.state_dict())
    Q = road_states(100, -10, 60, seed=5)
    np.testing.assert_array_equal(c.decision_function(Q), c2.decision_function(Q))


def test_non_finite_state_is_outside():
    c = InitiationClassifier(FM)
    c.fit(road_states(100))
    s = road_states(1)[0]
    s[0] = np.nan
    assert not c.contains(s) and not c.predict(s[None])[0]


def test_decision_stack_equals_each_classifiers_own_value_and_follows_refits():
    """The library's one-pass path gives every classifier's decision_one value exactly (svm with its
    own gamma, ball, empty; a non-finite state is -inf everywhere) and is rebuilt when a set changes."""
    svm_a = InitiationClassifier(FM, ClassifierConfig(gamma=0.7))
    svm_a.fit(road_states(300))
    svm_b = InitiationClassifier(FM, ClassifierConfig(gamma=2.0, nu=0.3))
    svm_b.fit(road_states(200, 30, 90, seed=3))
    ball = InitiationClassifier(FM)
    ball.fit(road_states(1, 10, 11))
    empty = InitiationClassifier(FM)
    classifiers = [svm_a, ball, empty, svm_b]
    assert [c.mode for c in classifiers] == ["svm", "ball", "empty", "svm"]
    stack = DecisionStack(classifiers)
    Q = road_states(200, -20, 110, seed=7)
    Q[5, 0] = np.nan
    for q in Q:
        f = FM.one(q)
        expected = [c.decision_one(f) for c in classifiers]
        assert stack.decisions(f).tolist() == expected
    assert stack.decisions(FM.one(Q[5])).tolist() == [-np.inf] * 4
    inside = [(stack.decisions(FM.one(q)) >= 0).tolist() for q in Q]
    assert any(row[0] for row in inside) and any(row[3] for row in inside) and not any(row[2] for row in inside)

    key = stack.key
    empty.fit(road_states(100, 0, 20, seed=9))
    refitted = DecisionStack(classifiers).key
    assert refitted != key  # a refit changes the key, so the library rebuilds
    assert not empty.fit(np.zeros((0, 8)))  # a refit on nothing keeps the set ...
    assert DecisionStack(classifiers).key == refitted  # ... and the key
    f = FM.one(road_states(1, 10, 11)[0])
    assert DecisionStack(classifiers).decisions(f)[2] == empty.decision_one(f) >= 0


def test_a_copied_or_unpickled_classifier_gets_a_fresh_version_and_the_same_set():
    import copy
    import pickle

    c = InitiationClassifier(FM)
    c.fit(road_states(200))
    Q = road_states(50, -10, 60, seed=5)
    for other in (copy.deepcopy(c), pickle.loads(pickle.dumps(c))):
        assert other.version != c.version
        np.testing.assert_array_equal(other.decision_function(Q), c.decision_function(Q))
