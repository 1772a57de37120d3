"""Motion primitives as options, learned by deep skill chaining (paper II.B-II.D; DESIGN §5).

* :mod:`hmp.options.features`   - :class:`FeatureMap`: the named, scaled features initiation sets see
* :mod:`hmp.options.classifier` - :class:`InitiationClassifier`: one-class SVM, safe on degenerate data,
  NumPy fast path
* :mod:`hmp.options.option`     - :class:`Option` ``(I, pi, beta)``, :class:`Phase`,
  :class:`TerminationKind`, :class:`CreationInfo`
* :mod:`hmp.options.chain`      - :class:`SkillChain`, :class:`ChainConfig` (K, N, timeouts, bounds),
  :func:`label_trajectory`
* :mod:`hmp.options.toy`        - :class:`PointMassRoadEnv`, a tiny drive-to-goal problem with the
  intersection's interface (tests, quick checks)
"""

from hmp.options.chain import ChainConfig, SkillChain, Trajectory, TrajectoryRecorder, label_trajectory
from hmp.options.classifier import ClassifierConfig, InitiationClassifier
from hmp.options.features import FEATURES, FeatureConfig, FeatureMap
from hmp.options.option import (
    CreationInfo,
    Option,
    OptionStats,
    Phase,
    SampleStore,
    TerminationKind,
    initiation_matrix,
)
from hmp.options.toy import PointMassRoadEnv

__all__ = [
    "ChainConfig",
    "ClassifierConfig",
    "CreationInfo",
    "FEATURES",
    "FeatureConfig",
    "FeatureMap",
    "InitiationClassifier",
    "Option",
    "OptionStats",
    "Phase",
    "PointMassRoadEnv",
    "SampleStore",
    "SkillChain",
    "TerminationKind",
    "Trajectory",
    "TrajectoryRecorder",
    "initiation_matrix",
    "label_trajectory",
]
