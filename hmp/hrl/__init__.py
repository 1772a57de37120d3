"""Decision layer: MP library, MP manager and the hierarchical agent (paper II.A, II.E; DESIGN §5).

The interface every method implements, :class:`hmp.agent_interface.Agent`, is not here: the baselines and
the reference drivers implement it without importing this package.

* :mod:`hmp.hrl.library`   - :class:`MPLibrary`: the MPs in DDQN order; save / load / describe
* :mod:`hmp.hrl.manager`   - :class:`MPManager`: covered or new (novelty test), MP creation and reuse
* :mod:`hmp.hrl.deciders`  - the decision layer, one :class:`~hmp.hrl.deciders.decider.Decider` per file: the
  paper's DDQN, the critic-guided choice; chosen by ``decision: {kind: ...}``
* :mod:`hmp.hrl.agent`     - :class:`HierarchicalAgent`: the paper's loop (decide, execute, store/learn/advance)
* :mod:`hmp.hrl.agent_config`    - :class:`HierarchicalConfig` (one :class:`~hmp.rl.LearnSchedule` per learner); saved configs
  of earlier versions
* :mod:`hmp.hrl.strategies` - the kept learning variants (where the fallback learns, which critic an MP ascends)
* :mod:`hmp.hrl.checkpoint` - the agent's save format (act identically, resume exactly)
* :mod:`hmp.hrl.policy`    - the acting-only policy artefact
"""

from hmp.hrl.agent import FALLBACK, HierarchicalAgent, HierarchicalConfig
from hmp.hrl.library import MPLibrary
from hmp.hrl.manager import ManagerConfig, MPManager

__all__ = [
    "FALLBACK",
    "HierarchicalAgent",
    "HierarchicalConfig",
    "MPLibrary",
    "MPManager",
    "ManagerConfig",
]
