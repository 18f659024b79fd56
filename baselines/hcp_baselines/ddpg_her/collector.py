"""DDPG+HER's episodes collected in a second process while the learner takes its gradient steps.

With `overlap`, the learner sends the acting state (the actor's weights, and HCP-I's learned
vectors) to an `EpisodeProcess`, which plays the next exploring episode on its own env while
the learner trains on the episode before. So episode k + 1 is played with the weights from
before episode k's gradient steps: the policy that explores lags by one episode's worth of
steps, and every collected episode is still followed by `gradient_steps` steps. The process
gets its reset and noise seeds from the learner's random generator, so a run is as repeatable
as the sequential one (though not the same run).

The process is forked (the env factory need not pickle) and makes its own env; a failure in
it reaches the learner with its traceback, and it ends when the learner's process does
(`hcp_baselines.common.forked`).
"""

from __future__ import annotations

import traceback
from typing import Any

import numpy as np
import torch

from hcp_baselines.common.forked import fork_server


def _serve(connection, algorithm) -> None:
    """The process's loop: a forked copy of `algorithm`, with its own env, plays episodes."""
    torch.set_num_threads(algorithm.config.torch_threads)
    algorithm.env = algorithm.env_factory(0)
    try:
        while True:
            message = connection.recv()
            if message[0] == "close":
                break
            _, acting_state, episodes, seed = message
            try:
                algorithm._load_acting_state(acting_state)
                algorithm.episodes, algorithm.rng = episodes, np.random.default_rng(seed)
                steps = algorithm.steps
                episode, success = algorithm._collect()
                connection.send((episode, success, algorithm.steps - steps))
            except Exception:  # the learner raises it, with this process's traceback
                connection.send({"error": traceback.format_exc()})
    finally:
        algorithm.env.close()


class EpisodeProcess:
    """One forked process that plays `algorithm`'s exploring episodes on request."""

    def __init__(self, algorithm) -> None:
        self.connection, self.process = fork_server(_serve, algorithm)
        self.pending = False

    def start(self, acting_state: dict[str, np.ndarray], episodes: int, seed: int) -> None:
        """Starts an episode with these weights, as if `episodes` had been played (the warm-up)."""
        self.connection.send(("collect", acting_state, episodes, seed))
        self.pending = True

    def result(self) -> tuple[Any, bool, int]:
        """The started episode, its success, and its env steps (waits for it)."""
        answer = self.connection.recv()
        self.pending = False
        if isinstance(answer, dict):
            raise RuntimeError(f"the episode process failed:\n{answer['error']}")
        return answer

    def close(self) -> None:
        try:
            if self.pending:
                self.connection.recv()
            self.connection.send(("close",))
        except (BrokenPipeError, EOFError, OSError):
            pass
        self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.terminate()
        self.connection.close()
