"""The reference's networks (section 4): SELU MLPs with fan-in uniform initialisation.

Actor: input -> 128 -> 256 -> 256 -> action, tanh output. Critic: input -> 128, then the action
joins the first hidden layer's output -> 256 -> 256 -> 1. Hidden layers are initialised
uniformly within +-1/sqrt(fan_in), the last layers within +-3e-3.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

LAST_LAYER_INIT = 3e-3


def _fan_in_linear(inputs: int, outputs: int, bound: float | None = None) -> nn.Linear:
    layer = nn.Linear(inputs, outputs)
    bound = inputs**-0.5 if bound is None else bound
    nn.init.uniform_(layer.weight, -bound, bound)
    nn.init.uniform_(layer.bias, -bound, bound)
    return layer


class Actor(nn.Module):
    def __init__(self, inputs: int, actions: int, hidden: Sequence[int] = (128, 256, 256)) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = inputs
        for size in hidden:
            layers += [_fan_in_linear(width, size), nn.SELU()]
            width = size
        layers += [_fan_in_linear(width, actions, LAST_LAYER_INIT), nn.Tanh()]
        self.net = nn.Sequential(*layers)

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return self.net(observation)


class Critic(nn.Module):
    """Q(s, a), with the action entering after the first hidden layer."""

    def __init__(self, inputs: int, actions: int, hidden: Sequence[int] = (128, 256, 256)) -> None:
        super().__init__()
        first, *rest = hidden
        self.first = nn.Sequential(_fan_in_linear(inputs, first), nn.SELU())
        layers: list[nn.Module] = []
        width = first + actions
        for size in rest:
            layers += [_fan_in_linear(width, size), nn.SELU()]
            width = size
        layers.append(_fan_in_linear(width, 1, LAST_LAYER_INIT))
        self.rest = nn.Sequential(*layers)

    def forward(self, observation: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.rest(torch.cat([self.first(observation), action], dim=-1)).squeeze(-1)
