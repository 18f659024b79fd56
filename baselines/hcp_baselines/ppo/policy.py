"""PPO's networks (reference section 4): policy and value MLPs of 128-128 SELU, a Gaussian
policy with a state-independent log-std that starts at 0.

Initialised as OpenAI Baselines' PPO2: orthogonal weights with gain sqrt(2) in the hidden
layers, 0.01 for the policy's mean and 1 for the value. The authors' code (`HCP-I/policy.py`)
draws them Xavier-normal, the policy's mean times 0.01, with zero biases: a difference listed
in docs/algorithms.md, kept because every PPO figure there was measured with this one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn


def _mlp(inputs: int, hidden: Sequence[int], outputs: int, last_gain: float) -> nn.Sequential:
    layers: list[nn.Module] = []
    width = inputs
    for size in hidden:
        layers += [_orthogonal(nn.Linear(width, size), np.sqrt(2)), nn.SELU()]
        width = size
    layers.append(_orthogonal(nn.Linear(width, outputs), last_gain))
    return nn.Sequential(*layers)


def _orthogonal(layer: nn.Linear, gain: float) -> nn.Linear:
    nn.init.orthogonal_(layer.weight, gain)
    nn.init.zeros_(layer.bias)
    return layer


class ActorCritic(nn.Module):
    def __init__(self, inputs: int, actions: int, hidden: Sequence[int] = (128, 128)) -> None:
        super().__init__()
        self.policy = _mlp(inputs, hidden, actions, 0.01)
        self.value = _mlp(inputs, hidden, 1, 1.0)
        self.log_std = nn.Parameter(torch.zeros(actions))

    def distribution(self, inputs: torch.Tensor) -> torch.distributions.Normal:
        return torch.distributions.Normal(self.policy(inputs), self.log_std.exp())

    def forward(self, inputs: torch.Tensor) -> tuple[torch.distributions.Normal, torch.Tensor]:
        return self.distribution(inputs), self.value(inputs).squeeze(-1)

    def act(
        self, inputs: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Sampled actions, their log-probabilities and the values for a batch of inputs:
        what `forward`'s distribution gives from the same random state (`generator`'s, else
        torch's global one), computed by the same operations without the modules' and the
        distribution's per-call overhead (which cost two thirds of the policy's time in a
        rollout step of 4 actors)."""
        with torch.no_grad():
            mean, value = _run(self.policy, inputs), _run(self.value, inputs).squeeze(-1)
            std = self.log_std.exp().expand_as(mean)
            action = torch.normal(mean, std, generator=generator)
            log_prob = -((action - mean) ** 2) / (2 * std**2) - std.log() - _LOG_SQRT_2PI  # Normal.log_prob
        return action, log_prob.sum(-1), value


_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))


def _run(layers: nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """`layers(x)` for this module's MLPs (linear layers and SELU), one function call per layer."""
    for layer in layers:
        if isinstance(layer, nn.Linear):
            x = nn.functional.linear(x, layer.weight, layer.bias)
        elif isinstance(layer, nn.SELU):
            x = torch.selu(x)
        else:
            x = layer(x)
    return x
