"""DDPG's update with its passes written out: the forward and backward passes of the
reference's SELU networks (`hcp_baselines.common.networks`) as explicit matrix products,
without autograd, and Adam's fused kernel called directly.

At batch 128 on one core the step is small enough that autograd's bookkeeping, its SELU
backward (which recomputes `exp` from the input; here it is read off the output) and
`Optimizer.step`'s Python cost as much as a third of it. The result is the same update
(tests/baselines/test_ddpg_her.py replays it against autograd and the textbook Adam); the
figures are in docs/algorithms.md.

Shapes: a batch of B rows; a linear layer's `weight` is (outputs, inputs), as in `nn.Linear`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import torch
from torch import nn

from hcp_baselines.common.networks import Actor, Critic

SELU_ALPHA = 1.6732632423543772
SELU_SCALE = 1.0507009873554805


def selu_backward(grad: torch.Tensor, output: torch.Tensor) -> torch.Tensor:
    """The gradient through SELU from its output: `scale` where it is positive, else
    `output + scale * alpha` (= scale * alpha * exp(input))."""
    return torch.ops.aten.elu_backward(grad, SELU_ALPHA, SELU_SCALE, 1.0, True, output)


class Linear(NamedTuple):
    """A linear layer's parameters (the module's own, read without `Module.__getattr__`)."""

    weight: nn.Parameter
    bias: nn.Parameter


def linear_layers(network: Actor | Critic) -> list[Linear]:
    """The network's linear layers, input first (the critic's first one sees the observation
    alone; the action joins its output)."""
    return [Linear(module.weight, module.bias) for module in network.modules() if isinstance(module, nn.Linear)]


class NetworkLayers(NamedTuple):
    """The linear layers of DDPG's four networks (the modules' own: an update moves them)."""

    actor: list[Linear]
    critic: list[Linear]
    actor_target: list[Linear]
    critic_target: list[Linear]

    @classmethod
    def of(cls, actor: Actor, critic: Critic, actor_target: Actor, critic_target: Critic) -> NetworkLayers:
        return cls(*(linear_layers(network) for network in (actor, critic, actor_target, critic_target)))


@dataclass
class Pass:
    """What a forward pass keeps for its backward: each layer's input, and its output."""

    inputs: list[torch.Tensor] = field(default_factory=list)
    output: torch.Tensor | None = None


def _linear(layer: Linear, x: torch.Tensor) -> torch.Tensor:
    return torch.addmm(layer.bias, x, layer.weight.t())


def actor_forward(layers: list[Linear], x: torch.Tensor) -> Pass:
    """SELU hidden layers, tanh output."""
    kept = Pass()
    for layer in layers[:-1]:
        kept.inputs.append(x)
        x = torch.selu_(_linear(layer, x))
    kept.inputs.append(x)
    kept.output = torch.tanh(_linear(layers[-1], x))
    return kept


def critic_forward(layers: list[Linear], x: torch.Tensor, action: torch.Tensor) -> Pass:
    """Q(x, action) of shape (B,), the action joining the first hidden layer's output."""
    first, *rest = layers
    kept = Pass(inputs=[x])
    x = torch.cat([torch.selu_(_linear(first, x)), action], dim=1)
    for layer in rest[:-1]:
        kept.inputs.append(x)
        x = torch.selu_(_linear(layer, x))
    kept.inputs.append(x)
    kept.output = _linear(rest[-1], x).squeeze(1)
    return kept


def _weight_gradients(layer: Linear, grad: torch.Tensor, x: torch.Tensor) -> None:
    layer.weight.grad = torch.mm(grad.t(), x)
    layer.bias.grad = grad.sum(0)


def critic_backward(
    layers: list[Linear], kept: Pass, grad_q: torch.Tensor, *, weights: bool = True, input_grad: bool = False
) -> tuple[torch.Tensor, torch.Tensor | None]:
    """Back from dL/dQ (B,): sets each layer's `.grad` when `weights`, and returns dL/d(action)
    and, with `input_grad`, dL/dx (else None)."""
    actions = kept.inputs[1].shape[1] - layers[0].weight.shape[0]
    grad = grad_q.unsqueeze(1)
    for index in range(len(layers) - 1, 0, -1):
        layer, x = layers[index], kept.inputs[index]
        if weights:
            _weight_gradients(layer, grad, x)
        grad = torch.mm(grad, layer.weight)
        if index > 1:
            grad = selu_backward(grad, x)
    grad_action = grad[:, -actions:]
    grad_x = None
    if weights or input_grad:
        first = layers[0]
        grad = selu_backward(grad[:, :-actions], kept.inputs[1][:, :-actions])
        if weights:
            _weight_gradients(first, grad, kept.inputs[0])
        if input_grad:
            grad_x = torch.mm(grad, first.weight)
    return grad_action, grad_x


def actor_backward(layers: list[Linear], kept: Pass, grad_action: torch.Tensor) -> None:
    """Back from dL/d(action): sets each layer's `.grad`."""
    grad = grad_action * (1 - kept.output * kept.output)  # through tanh
    for index in range(len(layers) - 1, -1, -1):
        layer, x = layers[index], kept.inputs[index]
        _weight_gradients(layer, grad, x)
        if index > 0:
            grad = selu_backward(torch.mm(grad, layer.weight), x)


def adam_step(optimiser: torch.optim.Adam) -> None:
    """`optimiser.step()` for an Adam built with `fused=True`: the same kernel on the same
    state, one call per parameter group, without the grouping and checks of `Optimizer.step`
    (a tenth of the gradient step at these sizes). Parameters without a gradient are skipped,
    as there."""
    for group in optimiser.param_groups:
        params = [p for p in group["params"] if p.grad is not None]
        if not params:
            continue
        for p in params:
            state = optimiser.state[p]
            if not state:  # as Adam initialises it
                state.update(
                    step=torch.zeros((), dtype=torch.float32, device=p.device),
                    exp_avg=torch.zeros_like(p, memory_format=torch.preserve_format),
                    exp_avg_sq=torch.zeros_like(p, memory_format=torch.preserve_format),
                )
        states = [optimiser.state[p] for p in params]
        steps = [state["step"] for state in states]
        torch._foreach_add_(steps, 1)
        beta1, beta2 = group["betas"]
        torch._fused_adam_(
            params,
            [p.grad for p in params],
            [state["exp_avg"] for state in states],
            [state["exp_avg_sq"] for state in states],
            [],
            steps,
            amsgrad=False,
            lr=group["lr"],
            beta1=beta1,
            beta2=beta2,
            weight_decay=group["weight_decay"],
            eps=group["eps"],
            maximize=False,
            grad_scale=None,
            found_inf=None,
        )


def check_fused_adam(optimiser: torch.optim.Adam) -> None:
    """Refuses an Adam that `adam_step` would not update as `step()` does."""
    for group in optimiser.param_groups:
        if not group.get("fused") or group["amsgrad"] or group["maximize"] or group.get("decoupled_weight_decay"):
            raise ValueError("adam_step takes a plain Adam built with fused=True")
