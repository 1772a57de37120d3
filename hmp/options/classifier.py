"""Initiation classifier of a motion primitive: a one-class SVM on :mod:`~hmp.options.features`
(paper II.D: "We train a one-class SVM classifier to autonomously learn it").

Fit: scikit-learn ``OneClassSVM(kernel="rbf", nu, gamma)`` on the features of the positive samples.
The decision threshold is then lowered (never raised) so that at least ``coverage`` of the positive
samples lie inside: the SVM's ``nu`` leaves about ``nu`` of its own training points outside, and along
a chain those would be holes between neighbouring initiation sets. ``nu`` therefore sets how smooth
the boundary is (the number of support vectors), ``coverage`` how much of the data it must hold.

Degenerate data never crashes:

* 0 samples (or 0 finite ones): ``fit`` returns ``False`` and changes nothing; a classifier never
  fitted contains nothing (``mode == "empty"``). A refit on zero positives keeps the previous set.
* fewer than 2 distinct samples (1 sample, or all identical): a ball of radius ``ball_radius``
  (feature units) around the sample (``mode == "ball"``).
* if libsvm fails for any other reason: the union of balls around (up to ``max_fit_samples``) samples.

Evaluation does not call scikit-learn: the RBF decision function ``sum_i a_i exp(-gamma |f - sv_i|^2)
- offset - threshold`` is computed with NumPy from the stored support vectors, so a fitted classifier
is plain arrays (saved with :meth:`state_dict`) and one state costs ~10-20 us (:meth:`contains`).
A state is inside when the decision value is ``>= 0``. Non-finite states are outside.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import asdict, dataclass

import numpy as np

from hmp.config import ANY
from hmp.options.features import FeatureMap

__all__ = ["ClassifierConfig", "InitiationClassifier", "DecisionStack", "RETIRED"]

# ClassifierConfig fields of earlier versions: the settings of the two-class (optimistic) set, a pilot
# variant that left the core in issue 29 (ChainConfig's ``initiation``); no value of them did anything alone
RETIRED = {"svc_c": ANY, "optimistic_margin": ANY}

_VERSIONS = itertools.count(1)  # one counter for all classifiers: a version names one set, once


@dataclass(frozen=True)
class ClassifierConfig:
    """One-class SVM settings (not in the paper; chosen for the fixed feature scales)."""

    nu: float = 0.1  # OneClassSVM nu: upper bound on the share of outliers / lower bound on SV share
    gamma: float = 1.0  # RBF gamma in feature units^-2 (length scale ~1 unit: 10 m, 5 m/s)
    coverage: float = 0.98  # share of the positive samples the set must contain (threshold lowered)
    ball_radius: float = 0.5  # feature units; the set around fewer than 2 distinct samples
    max_fit_samples: int = 2000  # uniform subsample (seeded) above this many samples
    tol: float = 1e-3  # libsvm tolerance

    def __post_init__(self) -> None:
        if not 0.0 < self.nu <= 1.0:
            raise ValueError(f"ClassifierConfig.nu must be in (0, 1], got {self.nu}")
        if not self.gamma > 0:
            raise ValueError(f"ClassifierConfig.gamma must be > 0, got {self.gamma}")
        if not 0.0 <= self.coverage <= 1.0:
            raise ValueError(f"ClassifierConfig.coverage must be in [0, 1], got {self.coverage}")
        if not self.ball_radius > 0:
            raise ValueError("ClassifierConfig.ball_radius must be > 0")
        if self.max_fit_samples < 2:
            raise ValueError("ClassifierConfig.max_fit_samples must be >= 2")


class InitiationClassifier:
    """The initiation set ``I`` of an option, as a set of states.

    Args:
        feature_map: the features the classifier sees (shared by all options of a library).
        config: SVM settings.
        seed: seeds the subsampling of large sample sets.

    Attributes: ``mode`` (``"empty" | "ball" | "svm"``), ``n_fit_samples``, ``n_fits``, ``version``
    (changes whenever the set does, unique over all classifiers: what :class:`DecisionStack` caches by).
    """

    def __init__(self, feature_map: FeatureMap, config: ClassifierConfig = ClassifierConfig(), seed: int = 0):
        self.feature_map = feature_map
        self.config = config
        self.rng = np.random.default_rng(seed)
        self.mode = "empty"
        self.n_fit_samples = 0
        self.n_fits = 0
        self._sv = np.zeros((0, feature_map.dim))  # support vectors (svm) or ball centres (ball)
        self._coef = np.zeros(0)  # dual coefficients (svm)
        self._offset = 0.0  # OneClassSVM offset_ (svm)
        self._threshold = 0.0  # calibrated decision threshold (<= 0) (svm)
        self.version = next(_VERSIONS)

    def __setstate__(self, state: dict) -> None:
        """A copy or an unpickled classifier takes a version of this process's counter (another
        process's versions could collide with this one's)."""
        self.__dict__.update(state)
        self.version = next(_VERSIONS)

    # ------------------------------------------------------------------ fitting
    @property
    def fitted(self) -> bool:
        return self.mode != "empty"

    @property
    def n_support(self) -> int:
        return int(self._sv.shape[0])

    def fit(self, states: np.ndarray) -> bool:
        """Fit on positive samples ``(n, 8)``; returns whether the set changed (see module doc)."""
        feats = self._features(states)
        if len(feats) == 0:
            return False
        cfg = self.config
        if len(feats) > cfg.max_fit_samples:
            feats = feats[self.rng.choice(len(feats), cfg.max_fit_samples, replace=False)]
        self.n_fit_samples = int(len(feats))
        self.n_fits += 1
        unique = np.unique(np.round(feats, 9), axis=0)
        if len(unique) < 2:
            self._set_balls(unique)
            return True
        try:
            from sklearn.svm import OneClassSVM

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                svm = OneClassSVM(kernel="rbf", nu=cfg.nu, gamma=cfg.gamma, tol=cfg.tol).fit(feats)
            sv = np.asarray(svm.support_vectors_, dtype=np.float64)
            coef = np.asarray(svm.dual_coef_, dtype=np.float64).reshape(-1)
            offset = float(np.asarray(svm.offset_).reshape(-1)[0])
            if len(sv) == 0 or not np.all(np.isfinite(coef)) or not np.isfinite(offset):
                raise ValueError("degenerate OneClassSVM solution")
        except Exception:  # noqa: BLE001 - never crash on odd data; fall back to balls
            self._set_balls(unique[: cfg.max_fit_samples])
            return True
        self.mode = "svm"
        self._sv, self._coef, self._offset, self._threshold = sv, coef, offset, 0.0
        dec = self._decision(feats)
        q = float(np.quantile(dec, 1.0 - cfg.coverage)) if cfg.coverage > 0 else 0.0
        self._threshold = min(0.0, q)
        self.version = next(_VERSIONS)
        return True

    def _features(self, states) -> np.ndarray:
        states = np.asarray(states, dtype=np.float64).reshape(-1, FeatureMap.STATE_DIM)
        feats = self.feature_map(states) if len(states) else np.zeros((0, self.feature_map.dim))
        return feats[np.all(np.isfinite(feats), axis=1)]

    def _set_balls(self, centres: np.ndarray) -> None:
        self.mode = "ball"
        self._sv = np.asarray(centres, dtype=np.float64).reshape(-1, self.feature_map.dim)
        self._coef = np.zeros(0)
        self._offset = 0.0
        self._threshold = 0.0
        self.version = next(_VERSIONS)

    # ------------------------------------------------------------------ evaluation
    def _decision(self, feats: np.ndarray) -> np.ndarray:
        """Decision values ``(B,)`` for features ``(B, F)`` (>= 0 inside)."""
        if self.mode == "empty":
            return np.full(len(feats), -np.inf)
        d2 = (
            np.einsum("ij,ij->i", feats, feats)[:, None]
            - 2.0 * feats @ self._sv.T
            + np.einsum("ij,ij->i", self._sv, self._sv)[None, :]
        )
        np.maximum(d2, 0.0, out=d2)
        if self.mode == "ball":
            out = self.config.ball_radius**2 - d2.min(axis=1)
        else:
            out = np.exp(-self.config.gamma * d2) @ self._coef - self._offset - self._threshold
        return np.where(np.all(np.isfinite(feats), axis=1), out, -np.inf)

    def decision_function(self, states: np.ndarray) -> np.ndarray:
        """Decision values of states ``(B, 8) -> (B,)``; ``>= 0`` is inside."""
        states = np.asarray(states, dtype=np.float64).reshape(-1, FeatureMap.STATE_DIM)
        if len(states) == 0:
            return np.zeros(0)
        return self._decision(self.feature_map(states))

    def predict(self, states: np.ndarray) -> np.ndarray:
        """Membership of states ``(B, 8) -> bool (B,)`` (vectorised)."""
        return self.decision_function(states) >= 0.0

    def decision_one(self, feats: np.ndarray) -> float:
        """Decision value of one feature vector ``(F,)`` (the per-step fast path)."""
        if self.mode == "empty":
            return -np.inf
        diff = self._sv - feats
        d2 = np.einsum("ij,ij->i", diff, diff)
        if self.mode == "ball":
            val = self.config.ball_radius**2 - float(d2.min())
        else:
            val = float(np.exp(-self.config.gamma * d2) @ self._coef) - self._offset - self._threshold
        return val if np.isfinite(val) else -np.inf

    def contains_features(self, feats: np.ndarray) -> bool:
        return self.decision_one(feats) >= 0.0

    def contains(self, state: np.ndarray) -> bool:
        """Whether one state ``(8,)`` is in the set (fast path, ~10-20 us)."""
        if self.mode == "empty":
            return False
        return self.decision_one(self.feature_map.one(state)) >= 0.0

    # ------------------------------------------------------------------ persistence
    def state_dict(self) -> dict:
        """Plain NumPy arrays and numbers (``np.savez``-able; no pickle)."""
        return {
            "mode": np.array(self.mode),
            "sv": self._sv.copy(),
            "coef": self._coef.copy(),
            "offset": np.array(self._offset),
            "threshold": np.array(self._threshold),
            "n_fit_samples": np.array(self.n_fit_samples),
            "n_fits": np.array(self.n_fits),
            "rng_state": np.array(repr(self.rng.bit_generator.state)),
        }

    def load_state_dict(self, d) -> None:
        self.mode = str(np.asarray(d["mode"]).item())
        self._sv = np.asarray(d["sv"], dtype=np.float64).reshape(-1, self.feature_map.dim)
        self._coef = np.asarray(d["coef"], dtype=np.float64).reshape(-1)
        self._offset = float(np.asarray(d["offset"]).item())
        self._threshold = float(np.asarray(d["threshold"]).item())
        self.n_fit_samples = int(np.asarray(d["n_fit_samples"]).item())
        self.n_fits = int(np.asarray(d["n_fits"]).item())
        self.version = next(_VERSIONS)
        if "rng_state" in d:
            import ast

            self.rng.bit_generator.state = ast.literal_eval(str(np.asarray(d["rng_state"]).item()))

    def config_dict(self) -> dict:
        return asdict(self.config)

    def __repr__(self) -> str:
        return f"InitiationClassifier(mode={self.mode}, n_support={self.n_support}, n_fit={self.n_fit_samples})"


class DecisionStack:
    """The decision values of several classifiers at one feature vector, in one pass (the per-step path
    of an MP library: 20 separate :meth:`InitiationClassifier.decision_one` calls cost ~0.3 ms a step).

    The support vectors of all classifiers are stacked once; per step the squared distances and the RBF
    terms are computed for all of them in one NumPy call each, and each classifier's value is then
    reduced from its own slice with the same operations as :meth:`~InitiationClassifier.decision_one`
    (tested equal). ``key`` is the classifiers' versions: rebuild the stack when it no longer matches.
    """

    def __init__(self, classifiers: list[InitiationClassifier]) -> None:
        self.key = tuple(c.version for c in classifiers)
        dim = classifiers[0].feature_map.dim if classifiers else 0
        self._parts: list[tuple[str, int, int, np.ndarray, float, float, float]] = []
        svs, gammas, start = [], [], 0
        for c in classifiers:
            n = c.n_support if c.mode != "empty" else 0
            self._parts.append((c.mode, start, start + n, c._coef, c._offset, c._threshold,
                                c.config.ball_radius**2))
            if n:
                svs.append(c._sv)
                gammas.append(np.full(n, -c.config.gamma))
            start += n
        self._sv = np.concatenate(svs) if svs else np.zeros((0, dim))
        self._neg_gamma = np.concatenate(gammas) if gammas else np.zeros(0)

    def decisions(self, feats: np.ndarray) -> np.ndarray:
        """``(n_classifiers,)`` decision values of one feature vector ``(F,)`` (``-inf`` outside/empty)."""
        diff = self._sv - feats
        d2 = np.einsum("ij,ij->i", diff, diff)
        rbf = np.exp(self._neg_gamma * d2)
        out = [-math.inf] * len(self._parts)
        for k, (mode, a, b, coef, offset, threshold, r2) in enumerate(self._parts):
            if mode == "svm":
                val = float(rbf[a:b] @ coef) - offset - threshold
            elif mode == "ball":
                val = r2 - float(d2[a:b].min())
            else:
                continue
            if math.isfinite(val):
                out[k] = val
        return np.array(out)
