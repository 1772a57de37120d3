"""Neural networks of the two layers (paper III.C, Table I).

* :class:`Actor`    - DDPG policy pi(s) of a motion primitive: Linear -> ReLU -> BatchNorm1d per hidden
  layer, final Linear -> tanh (one output: throttle > 0, brake < 0).
* :class:`Critic`   - DDPG action value Q(s, a): MLP on concat(s, a), ReLU hidden layers, scalar output.
* :class:`QNetwork` - DDQN option values Q(s, o) for every option o: ReLU MLP whose last Linear has one
  node per option and can :meth:`~QNetwork.grow` when a new motion primitive is added.

Shapes: ``obs`` is ``(B, obs_dim)`` float32 (already scaled, see :mod:`hmp.rl.torch_scaling`), ``act`` is
``(B, act_dim)`` float32 in [-1, 1].

BatchNorm and train/eval mode: the actor's BatchNorm layers normalise with the batch statistics in
train mode (used for gradient steps, batch >= 2) and with the running statistics in eval mode (used to
act, any batch size including 1). :class:`hmp.rl.ddpg.DDPG` acts through
:meth:`Actor.forward_running_stats`, which is eval mode without switching modes; code that calls an
:class:`Actor` directly on a single observation must call ``actor.eval()`` first.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import nn

__all__ = ["Actor", "Critic", "QNetwork", "mlp"]

# Final-layer init of DDPG (Lillicrap et al., 2016, sec. 7): uniform(-3e-3, 3e-3) so that the initial
# actions and Q values are near zero. The paper under reimplementation is silent on initialisation.
DDPG_FINAL_INIT = 3e-3


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int, *, batch_norm: bool = False,
        layer_norm: bool = False) -> nn.Sequential:
    """``Linear [-> LayerNorm] -> ReLU [-> BatchNorm1d]`` for each hidden size, then a final ``Linear(out_dim)``."""
    layers: list[nn.Module] = []
    last = in_dim
    for width in hidden:
        layers.append(nn.Linear(last, width))
        if layer_norm:
            layers.append(nn.LayerNorm(width))
        layers.append(nn.ReLU())
        if batch_norm:
            layers.append(nn.BatchNorm1d(width))
        last = width
    layers.append(nn.Linear(last, out_dim))
    return nn.Sequential(*layers)


def _uniform_init_(layer: nn.Linear, bound: float | None) -> None:
    if bound is not None:
        nn.init.uniform_(layer.weight, -bound, bound)
        nn.init.uniform_(layer.bias, -bound, bound)


class Actor(nn.Module):
    """Deterministic policy ``pi(s) -> a`` in [-1, 1]^act_dim (paper III.C(2)).

    Each hidden layer is ``Linear -> ReLU -> BatchNorm1d`` ("each hidden layer is followed by ReLU
    activation and batch normalization"), the output ``Linear -> tanh``.

    Args:
        obs_dim: observation size.
        act_dim: action size (1 in the paper: throttle/brake).
        hidden: hidden layer widths, Table I: (400, 300).
        final_init: the output layer's weights and bias are drawn from U(-final_init, final_init)
            (Lillicrap et al.); ``None`` keeps PyTorch's default init.
        batch_norm: ``False`` drops the BatchNorm layers (``Linear -> ReLU`` per hidden layer, as TD3's
            actor, :mod:`hmp.rl.td3`).
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int = 1,
        hidden: Sequence[int] = (400, 300),
        *,
        final_init: float | None = DDPG_FINAL_INIT,
        batch_norm: bool = True,
    ) -> None:
        super().__init__()
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        self.net = mlp(self.obs_dim, tuple(hidden), self.act_dim, batch_norm=batch_norm)
        _uniform_init_(self.net[-1], final_init)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """``(B, obs_dim) -> (B, act_dim)`` in [-1, 1]."""
        return torch.tanh(self.net(obs))

    def forward_running_stats(self, obs: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` as in eval mode (BatchNorm with its running statistics), whatever the mode.

        The same kernels as ``self.eval(); self(obs)`` (bit-identical, tested), without switching the
        mode of every submodule and back: acting on one observation per env step takes half the time.
        Call it under ``torch.no_grad()`` / ``torch.inference_mode()``; it updates no statistics.

        The layers are walked through a plan made once (no ``isinstance`` per layer), and BatchNorm calls
        ``torch.native_batch_norm``, the kernel ``F.batch_norm`` reaches on the CPU, without its Python
        (issue 42; :meth:`forward_running_stats_reference` is the earlier form, kept for the tests).
        """
        plan = self.__dict__.get("_eval_plan")
        if plan is None:
            plan = self.__dict__["_eval_plan"] = [
                (1, m) if isinstance(m, nn.Linear) else (2, m) if isinstance(m, nn.ReLU)
                else (3, m) if isinstance(m, nn.BatchNorm1d) and m.running_mean is not None else (0, m)
                for m in self.net]
        x = obs
        for kind, layer in plan:
            if kind == 1:
                x = F.linear(x, layer.weight, layer.bias)
            elif kind == 2:
                x = torch.relu(x)
            elif kind == 3:
                x = torch.native_batch_norm(x, layer.weight, layer.bias, layer.running_mean, layer.running_var,
                                            False, 0.0, layer.eps)[0]
            else:
                x = layer(x)
        return torch.tanh(x)

    def forward_running_stats_reference(self, obs: torch.Tensor) -> torch.Tensor:
        """:meth:`forward_running_stats` as it was before issue 42 (the layers' functional forms)."""
        x = obs
        for layer in self.net:  # the layers' functional forms: no module-call overhead, the same kernels
            if isinstance(layer, nn.BatchNorm1d):
                x = F.batch_norm(x, layer.running_mean, layer.running_var, layer.weight, layer.bias,
                                 training=False, momentum=0.0, eps=layer.eps)
            elif isinstance(layer, nn.Linear):
                x = F.linear(x, layer.weight, layer.bias)
            elif isinstance(layer, nn.ReLU):
                x = F.relu(x)
            else:
                x = layer(x)
        return torch.tanh(x)


class Critic(nn.Module):
    """Action value ``Q(s, a)`` (paper III.C(2)): MLP on ``concat(s, a)`` with ReLU hidden layers.

    Args:
        obs_dim, act_dim: input sizes.
        hidden: hidden layer widths, Table I: (400, 300).
        final_init: as for :class:`Actor`.
        layer_norm: a LayerNorm after each hidden Linear, before its ReLU (not in the paper; issue 41's
            stability lever, as in DroQ, Hiraoka et al. 2022, and Ball et al. 2023). Not on the lean path
            (:mod:`hmp.rl.lean`): the autograd reference updates such a critic.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int = 1,
        hidden: Sequence[int] = (400, 300),
        *,
        final_init: float | None = DDPG_FINAL_INIT,
        layer_norm: bool = False,
    ) -> None:
        super().__init__()
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        self.net = mlp(self.obs_dim + self.act_dim, tuple(hidden), 1, layer_norm=layer_norm)
        _uniform_init_(self.net[-1], final_init)

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """``(B, obs_dim), (B, act_dim) -> (B,)``."""
        return self.net(torch.cat((obs, act), dim=1)).squeeze(1)


class QNetwork(nn.Module):
    """Option values ``Q(s, .)``: ReLU MLP with a final Linear of ``n_actions`` nodes (paper III.C(1)).

    The final layer is ``self.head``; everything before it is ``self.body``. :meth:`grow` adds output
    nodes ("when a new MP is created, we add a new node in the final layer") and keeps every old weight.

    Args:
        obs_dim: observation size.
        n_actions: number of options (output nodes), >= 1.
        hidden: hidden layer widths, Table I: (256, 128).
    """

    def __init__(self, obs_dim: int, n_actions: int, hidden: Sequence[int] = (256, 128)) -> None:
        super().__init__()
        if n_actions < 1:
            raise ValueError(f"n_actions must be >= 1, got {n_actions}")
        self.obs_dim = int(obs_dim)
        hidden = tuple(hidden)
        layers: list[nn.Module] = []
        last = self.obs_dim
        for width in hidden:
            layers += [nn.Linear(last, width), nn.ReLU()]
            last = width
        self.body = nn.Sequential(*layers)
        self.head = nn.Linear(last, int(n_actions))

    @property
    def n_actions(self) -> int:
        return self.head.out_features

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """``(B, obs_dim) -> (B, n_actions)``.

        The head is evaluated as an elementwise product and a sum over the hidden dimension, not by
        ``nn.Linear``'s GEMM: BLAS kernels choose their blocking by the output width, so after
        :meth:`grow` the old options' Q values would differ in the last bit. With the explicit
        reduction, ``Q(s, o)`` depends on row ``o`` of the head only and growing leaves it bit-exact
        (cost: ~0.03 ms per batch of 64).
        """
        z = self.body(obs)
        return (z.unsqueeze(1) * self.head.weight).sum(-1) + self.head.bias

    @torch.no_grad()
    def grow(self, n_new: int = 1, *, copy_from: int | None = None) -> None:
        """Replace the final layer by one with ``n_new`` more output nodes.

        Rows ``0 .. n_actions-1`` of the new weight and bias are exact copies of the old ones, so the
        Q values of the old actions are unchanged. The new rows get PyTorch's default ``nn.Linear``
        init (Kaiming-uniform weights, uniform bias, bound 1/sqrt(fan_in): about as small as the first
        untrained layer's outputs), drawn from torch's global RNG (seed it, or use
        :meth:`hmp.rl.ddqn.DDQN.grow` which does). With ``copy_from=i`` the new rows instead copy row
        ``i`` (the new option starts with the value estimate of option ``i``).

        The head is a new ``nn.Parameter``: an optimiser over the old parameters must be rebuilt
        (:meth:`hmp.rl.ddqn.DDQN.grow` does it).
        """
        if n_new < 1:
            raise ValueError(f"n_new must be >= 1, got {n_new}")
        old = self.head
        n_old = old.out_features
        new = nn.Linear(old.in_features, n_old + n_new).to(device=old.weight.device, dtype=old.weight.dtype)
        new.weight[:n_old].copy_(old.weight)
        new.bias[:n_old].copy_(old.bias)
        if copy_from is not None:
            if not 0 <= copy_from < n_old:
                raise IndexError(f"copy_from={copy_from} out of range for {n_old} actions")
            new.weight[n_old:].copy_(old.weight[copy_from].expand(n_new, -1))
            new.bias[n_old:].fill_(old.bias[copy_from].item())
        new.train(old.training)
        self.head = new
