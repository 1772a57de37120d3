"""The lean update path of DDPG and TD3 (issue 42): the same numbers as autograd, with less Python around them.

:meth:`hmp.rl.ddpg.DDPG.update` (and :class:`~hmp.rl.td3.TD3`'s, and so every MP's DDPG) runs its gradient
steps here when the learner's configuration allows it (:func:`lean_supported`, decided once when the learner
is built); the autograd code stays as the pinned reference (``DDPG.update_reference``), which the equality
tests (``tests/rl/test_lean_update.py``) and ``hmp bench learn`` run beside this one.

What it does differently, and why the bits stay the same:

* **forward and backward by hand, with the aten kernels autograd calls.** The forward is the modules' own
  ops (``addmm(b, x, W.t())``, ``relu``, ``native_batch_norm``, ``tanh``) under ``no_grad``; the backward calls,
  in the same order and on tensors of the same shapes and strides, the kernels that autograd's nodes call
  for them (``mse_loss_backward``, ``threshold_backward``, ``tanh_backward``, ``native_batch_norm_backward``,
  ``mm(g, W)`` for an input's gradient, ``mm(g.t(), x)`` for a weight's, ``g.sum(0, keepdim=True)`` for a
  bias's), as listed by a ``TorchDispatchMode`` trace of the reference update in torch 2.13. Nothing is
  recorded for autograd, and only the gradients an update needs are computed (the critic's weights get none
  in the actor step, so no ``requires_grad`` toggling).
* **Adam without the optimiser's Python.** One ``torch._fused_adam_`` call per network on the state
  tensors that ``torch.optim.Adam(fused=True)`` keeps, after the same ``_foreach_add_(steps, 1)``: what
  ``Adam.step`` calls, without its grouping and checks (the first step of a fresh optimiser, which creates
  the state, goes through ``Adam.step`` itself). The gradients go straight to the kernel: ``p.grad`` stays
  ``None``.
* the soft updates are :class:`~hmp.rl.ddpg.SoftUpdate`'s, unchanged.

Private and semi-private torch APIs used: ``torch._fused_adam_``, ``torch.ops.aten.{mse_loss_backward,
threshold_backward, tanh_backward, native_batch_norm_backward}`` and ``torch.native_batch_norm``. A torch
release that changes what autograd or ``Adam.step`` call makes the equality tests fail (they compare every
tensor after many updates against the reference); rerun the dispatch trace then
(``tests/rl/test_lean_update.py::test_reference_calls_the_kernels_the_lean_path_mirrors``).

Not covered (the reference runs instead, chosen when the learner is built or by the call's own arguments):
gradient clipping (``max_grad_norm``), an optimiser that is not ``Adam(fused=True)`` with one parameter
group and no amsgrad/maximize/capturable/differentiable, networks other than hmp's ``Actor``/``Critic`` of
float32 CPU ``Linear``/``ReLU``/``BatchNorm1d`` layers, and the cloning term of ``DDPG.update``.
"""

from __future__ import annotations

import torch
from torch import nn

from hmp.rl.networks import Actor, Critic

__all__ = ["lean_supported", "critic_step_grads", "actor_step_grads", "adam_step", "mlp_q"]

_aten = torch.ops.aten
_MEAN = 1  # at::Reduction::Mean


def _plain_adam(opt) -> bool:
    if type(opt) is not torch.optim.Adam or len(opt.param_groups) != 1:
        return False
    g = opt.param_groups[0]
    return (g.get("fused") is True and not g["amsgrad"] and not g["maximize"] and not g["capturable"]
            and not g["differentiable"] and not g.get("decoupled_weight_decay", False)
            and not isinstance(g["lr"], torch.Tensor) and not any(isinstance(b, torch.Tensor) for b in g["betas"]))


def _plain_layers(net: nn.Module) -> bool:
    for m in net.net:
        if isinstance(m, nn.BatchNorm1d):
            if not (m.affine and m.track_running_stats and m.momentum is not None):
                return False
        elif not isinstance(m, (nn.Linear, nn.ReLU)):
            return False
    return all(p.dtype == torch.float32 and p.device.type == "cpu" for p in net.parameters())


def lean_supported(actor: nn.Module, critics: list[nn.Module], optimizers: list, max_grad_norm) -> bool:
    """Whether the lean path reproduces the reference for these networks and optimisers (module docstring)."""
    return (max_grad_norm is None and type(actor) is Actor and all(type(c) is Critic for c in critics)
            and _plain_layers(actor) and all(_plain_layers(c) for c in critics)
            and all(_plain_adam(o) for o in optimizers))


def _blocks(net: nn.Sequential) -> tuple[list[tuple[nn.Linear, nn.BatchNorm1d | None]], nn.Linear]:
    """``[(Linear, BatchNorm or None) per hidden layer]`` (each Linear followed by ReLU) and the last Linear."""
    layers = list(net)
    blocks, i = [], 0
    while i < len(layers) - 1:
        lin, bn = layers[i], None
        i += 2  # Linear, ReLU
        if i < len(layers) and isinstance(layers[i], nn.BatchNorm1d):
            bn, i = layers[i], i + 1
        blocks.append((lin, bn))
    return blocks, layers[-1]


def _linear(x: torch.Tensor, lin: nn.Linear) -> torch.Tensor:
    return torch.addmm(lin.bias, x, lin.weight.t())  # what F.linear calls on a 2-D input


def _critic_forward(critic: Critic, obs: torch.Tensor, act: torch.Tensor) -> tuple[torch.Tensor, list[torch.Tensor]]:
    """``Q(s, a)`` ``(B, 1)`` and the input of every Linear (the concatenated input, then each ReLU's output)."""
    blocks, last = _plan(critic)
    h = torch.cat((obs, act), dim=1)
    inputs = [h]
    for lin, _ in blocks:
        h = torch.relu(_linear(h, lin))
        inputs.append(h)
    return _linear(h, last), inputs


@torch.no_grad()
def mlp_q(critic: Critic, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
    """``critic(obs, act)`` ``(B,)`` with the same kernels, without the module calls."""
    return _critic_forward(critic, obs, act)[0].squeeze(1)


def _critic_backward(critic: Critic, inputs: list[torch.Tensor], g: torch.Tensor, weight_grads: bool,
                     input_grad: bool) -> tuple[list[torch.Tensor], torch.Tensor | None]:
    """From ``g`` = dL/dQ ``(B, 1)``: the weight and bias gradients (in ``critic.parameters()`` order) if
    ``weight_grads``, and dL/d(concatenated input) ``(B, obs_dim + act_dim)`` if ``input_grad``."""
    blocks, last = _plan(critic)
    lins = [lin for lin, _ in blocks] + [last]
    grads: list[torch.Tensor] = []
    for i in range(len(lins) - 1, -1, -1):
        lin, x = lins[i], inputs[i]
        if weight_grads:
            grads.append(g.sum(0, keepdim=True).view(lin.bias.shape))
            grads.append(torch.mm(g.t(), x))
        if i > 0 or input_grad:
            g = torch.mm(g, lin.weight)
            if i > 0:
                g = _aten.threshold_backward(g, x, 0)
    grads.reverse()  # built as (b, W) from the last layer: now (W, b) from the first
    return grads, (g if input_grad else None)


@torch.no_grad()
def critic_step_grads(critics: list[Critic], obs: torch.Tensor, act: torch.Tensor, y: torch.Tensor
                      ) -> tuple[torch.Tensor, torch.Tensor, list[torch.Tensor]]:
    """The critics' regression step: loss ``sum_j MSE(Q_j(s, a), y)``, ``Q_1(s, a)`` ``(B,)`` and every
    critic's parameter gradients, concatenated in order (as autograd computes for ``loss.backward()``)."""
    qs, saved = [], []
    for c in critics:
        q, inputs = _critic_forward(c, obs, act)
        qs.append(q.squeeze(1))
        saved.append(inputs)
    loss = torch.nn.functional.mse_loss(qs[0], y)
    for q in qs[1:]:
        loss = loss + torch.nn.functional.mse_loss(q, y)
    one = torch.ones_like(loss)
    grads: list[torch.Tensor] = []
    for c, q, inputs in zip(critics, qs, saved):
        g = _aten.mse_loss_backward(one, q, y, _MEAN).unsqueeze(1)
        grads += _critic_backward(c, inputs, g, weight_grads=True, input_grad=False)[0]
    return loss, qs[0], grads


@torch.no_grad()
def actor_step_grads(actor: Actor, critic: Critic, obs: torch.Tensor, critic_obs: torch.Tensor
                     ) -> tuple[torch.Tensor, list[torch.Tensor]]:
    """The policy step (eq. 4): loss ``-mean critic(critic_obs, pi(obs))`` with the actor in train mode
    (BatchNorm on batch statistics; the running statistics and ``num_batches_tracked`` updated as the module
    does), and the actor's parameter gradients in ``actor.parameters()`` order. The critic gets none."""
    blocks, last = _plan(actor)
    h, saved = obs, []  # per block: (its input, ReLU output, BatchNorm output, save_mean, save_invstd)
    for lin, bn in blocks:
        r = torch.relu(_linear(h, lin))
        if bn is None:
            saved.append((h, r, None, None, None))
            h = r
            continue
        bn.num_batches_tracked.add_(1)
        out, mean, invstd = torch.native_batch_norm(r, bn.weight, bn.bias, bn.running_mean, bn.running_var, True,
                                                    bn.momentum, bn.eps)
        saved.append((h, r, out, mean, invstd))
        h = out
    a = torch.tanh(_linear(h, last))
    q, c_inputs = _critic_forward(critic, critic_obs, a)
    loss = q.squeeze(1).mean().neg()

    n = q.shape[0]
    g = torch.ones_like(loss).neg().expand(n).div(n).unsqueeze(1)  # MeanBackward, NegBackward
    g_in = _critic_backward(critic, c_inputs, g, weight_grads=False, input_grad=True)[1]
    g = _aten.tanh_backward(g_in.narrow(1, critic_obs.shape[1], a.shape[1]), a)
    grads = [g.sum(0, keepdim=True).view(last.bias.shape), torch.mm(g.t(), h)]  # reversed below
    g = torch.mm(g, last.weight)
    for k in range(len(blocks) - 1, -1, -1):
        (lin, bn), (x, r, out, mean, invstd) = blocks[k], saved[k]
        if bn is not None:
            g, gw, gb = _aten.native_batch_norm_backward(g, r, bn.weight, bn.running_mean, bn.running_var, mean,
                                                         invstd, True, bn.eps, [True, True, True])
            grads += [gb, gw]
        g = _aten.threshold_backward(g, r, 0)
        grads += [g.sum(0, keepdim=True).view(lin.bias.shape), torch.mm(g.t(), x)]
        if k > 0:
            g = torch.mm(g, lin.weight)
    grads.reverse()
    return loss, grads


def adam_step(opt: torch.optim.Adam, grads: list[torch.Tensor]) -> None:
    """One ``Adam(fused=True).step()`` of the optimiser's parameters (its single group, in its order) with
    ``grads``: ``_foreach_add_(steps, 1)`` and ``torch._fused_adam_``, as ``Adam.step`` calls them. The
    first step (no state yet) runs ``Adam.step`` itself, which creates the state."""
    params = opt.param_groups[0]["params"]
    if len(params) != len(grads):
        raise ValueError(f"adam_step: {len(grads)} gradients for {len(params)} parameters")
    state = opt.state
    states = [state.get(p) for p in params]
    if not all(states):
        for p, g in zip(params, grads):
            p.grad = g
        opt.step()
        for p in params:
            p.grad = None
        return
    group = opt.param_groups[0]
    steps = [s["step"] for s in states]
    beta1, beta2 = group["betas"]
    with torch.no_grad():
        torch._foreach_add_(steps, 1)
        torch._fused_adam_(params, grads, [s["exp_avg"] for s in states], [s["exp_avg_sq"] for s in states], [],
                           steps, amsgrad=False, lr=group["lr"], beta1=beta1, beta2=beta2,
                           weight_decay=group["weight_decay"], eps=group["eps"], maximize=False, grad_scale=None,
                           found_inf=None)


def _plan(net: nn.Module):
    """``_blocks(net.net)``, worked out once and kept in the module's ``__dict__`` (copied with it)."""
    plan = net.__dict__.get("_lean_blocks")
    if plan is None:
        plan = net.__dict__["_lean_blocks"] = _blocks(net.net)
    return plan
