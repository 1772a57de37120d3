"""Where the execution layer's transitions go (:meth:`hmp.hrl.agent.HierarchicalAgent.observe`): every
step to the fallback's replay memory, and to the memory of each MP that receives it (the running MP and
every MP whose initiation set contains the state), through one :class:`~hmp.rl.nstep.NStepWriter` per
memory. With ``HierarchicalConfig.n_step`` 1 (the paper's one-step targets) each row goes straight in.

With ``n_step`` > 1 (issue 41) a row holds up to ``n`` rewards and bootstraps ``gamma**k`` later, as in the
flat learners. The fallback sees every step, so its rows are the flat learners'. An MP sees the steps of
its own stretches; where a stretch breaks off (a step it does not receive), its pending rows are stored
then, their returns cut at the last state it received. At the episode's end every writer is empty, so a
checkpoint (written at episode ends) holds no pending step. The rows an MP is created with (from the
trajectories that made it, :mod:`hmp.options.chain`) stay one-step; the target discounts each row by its
own ``k``, so both kinds of row mix in one memory.
"""

from __future__ import annotations

from hmp.rl.nstep import NStepWriter

__all__ = ["ExecutionReplay"]


class ExecutionReplay:
    """The fallback's writer and one writer per receiving MP (by MP id), made as they are first needed."""

    def __init__(self, n: int, gamma: float) -> None:
        self.n, self.gamma = int(n), float(gamma)
        self._writers: dict[object, NStepWriter] = {}

    def _writer(self, key, buffer) -> NStepWriter:
        w = self._writers.get(key)
        if w is None or w.buffer is not buffer:  # a new MP, or a memory replaced (a loaded agent)
            w = self._writers[key] = NStepWriter(buffer, self.n, self.gamma)
        return w

    def store(self, fallback_buffer, receivers, obs, action, reward: float, next_obs, terminated: bool,
              truncated: bool) -> None:
        """One env step into the fallback's memory and each of ``receivers``' (options); the pending rows of
        an MP that does not receive this step are stored now."""
        if self.n == 1:  # the paper's one-step rows: straight in, no writers to keep
            fallback_buffer.add(obs, action, reward, next_obs, terminated)
            for option in receivers:
                option.buffer.add(obs, action, reward, next_obs, terminated)
            return
        self._writer("fallback", fallback_buffer).add(obs, action, reward, next_obs, terminated, truncated)
        received = {"fallback"}
        for option in receivers:
            self._writer(option.id, option.buffer).add(obs, action, reward, next_obs, terminated, truncated)
            received.add(option.id)
        for key, w in self._writers.items():
            if key not in received and len(w):
                w.flush()

    def end_episode(self) -> None:
        """Store whatever is still pending (an episode the caller stopped before it ended) and forget the
        writers: the library may change now."""
        for w in self._writers.values():
            w.flush()
        self._writers.clear()

    def pending(self) -> int:
        """Steps held back over all writers."""
        return sum(len(w) for w in self._writers.values())
