"""The paper's test protocol (SEED Fig. 9): trials of robots from a split's pool, mean +- std.

A pool is evaluated in `trials` trials of `robots` robots each. The robots of trial k are the
pool's robots k * robots ... (k + 1) * robots - 1 in the pool's frozen order (wrapping round a
pool smaller than trials x robots), forced by id at each reset, so that a result does not
depend on how the env would have drawn them, and each result names its robots. Episode j of
trial k starts from reset seed `seed + k * robots + j`: the same start and goal for every
algorithm. Manipulator episodes run in evaluation mode (an episode ends at its first success);
hopper episodes run up to `HOPPER_TEST_STEPS` steps, as the paper tests them (validation during
training passes `hopper_steps=1000`, the training episodes' length).

The score of a trial is its success rate (manipulators) or its mean return (hopper); a pool's
result is the mean and standard deviation (population, numpy's default) of its trials' scores,
with the mean final distance to the goal (manipulators), distance travelled (hopper) and the
mean episode length. Each trial also keeps every episode's final distance (or distance
travelled) and length, in its robots' order: SEED Fig. 11 draws their distributions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hcp_bench.algorithms import Algorithm
from hcp_bench.envs.tasks import UNCHECKED, get_task
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.splits import Split, load_split

HOPPER_TEST_STEPS = 2048
"""Steps of a test episode on the hopper (SEED B.2); training episodes stop at 1000."""


@dataclass(frozen=True)
class TrialResult:
    robots: tuple[str, ...]
    score: float
    """Success rate (manipulators) or mean return (hopper)."""
    distance: float
    """Mean final distance to the goal (m; manipulators) or distance travelled (m; hopper)."""
    length: float
    """Mean episode length (steps)."""
    distances: tuple[float, ...] = ()
    """Each episode's final distance (distance travelled on the hopper), in the order of
    `robots`; empty in results recorded before 2026-12-18, which kept the means only."""
    lengths: tuple[int, ...] = ()
    """Each episode's length (steps), as `distances`."""


@dataclass(frozen=True)
class PoolResult:
    split: str
    pool: str
    task: str
    metric: str
    """`success` or `return`."""
    seed: int
    trials: tuple[TrialResult, ...]

    @property
    def mean(self) -> float:
        return float(np.mean([trial.score for trial in self.trials]))

    @property
    def std(self) -> float:
        return float(np.std([trial.score for trial in self.trials]))

    @property
    def distance(self) -> float:
        """The trials' mean final distance (m; manipulators) or distance travelled (m; hopper)."""
        return float(np.mean([trial.distance for trial in self.trials]))

    def summary(self) -> str:
        trials, robots = len(self.trials), len(self.trials[0].robots)
        distance = self.distance
        length = float(np.mean([t.length for t in self.trials]))
        if self.metric == "success":
            score = f"success {100 * self.mean:.1f} +- {100 * self.std:.1f} %"
            where = f"final distance {distance:.3f} m"
        else:
            score = f"return {self.mean:.1f} +- {self.std:.1f}"
            where = f"travelled {distance:.2f} m"
        return f"{self.pool}: {score} ({trials} trials x {robots} robots), {where}, length {length:.0f}"

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data.update(mean=self.mean, std=self.std)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PoolResult:
        trials = tuple(
            TrialResult(
                tuple(t["robots"]),
                float(t["score"]),
                float(t["distance"]),
                float(t["length"]),
                tuple(float(d) for d in t.get("distances", ())),
                tuple(int(n) for n in t.get("lengths", ())),
            )
            for t in data["trials"]
        )
        return cls(data["split"], data["pool"], data["task"], data["metric"], int(data["seed"]), trials)


def _check_counts(trials: int, robots: int) -> None:
    if trials < 1 or robots < 1:
        raise ValueError(f"trials and robots must be at least 1, got {trials} and {robots}")


def trial_robots(split: Split | str, pool: str, trials: int, robots: int) -> list[tuple[str, ...]]:
    """The robot ids of each trial: consecutive blocks of the pool's frozen order (round again
    where the pool holds fewer than trials x robots; a ValueError where one trial would hold a
    robot twice). `split`: the split, or its name."""
    _check_counts(trials, robots)
    split = load_split(split) if isinstance(split, str) else split
    ids = [spec.robot_id for spec in split.robots(pool)]
    if robots > len(ids):
        raise ValueError(
            f"pool {pool} of split {split.name} holds {len(ids)} robots: a trial of {robots} would repeat some"
        )
    return [tuple(ids[(k * robots + j) % len(ids)] for j in range(robots)) for k in range(trials)]


def evaluation_env(
    algorithm_class: type[Algorithm], split: str, pool: str, task: str, hopper_steps: int = HOPPER_TEST_STEPS
):
    """The task's env on `pool` for testing, with the hardware the algorithm needs."""
    definition = get_task(task)
    if definition.family == "hopper":
        env = definition.make(split=split, pool=pool, max_episode_steps=hopper_steps, **UNCHECKED)
    else:
        env = definition.make(split=split, pool=pool, mode="eval", **UNCHECKED)
    if algorithm_class.hardware is not None:
        from hcp_bench.wrappers import HardwareObservation

        env = HardwareObservation(env, algorithm_class.hardware)
    return env


def untrained_algorithm(name: str, split: str, task: str, seed: int = 0) -> Algorithm:
    """An algorithm that learns nothing (oracle, zero-action, random), built with its `paper`
    preset to be tested on `split`'s `task`, as `hcp-bench eval --algo` tests it."""
    from hcp_bench.algorithms import construct, get_algorithm

    algorithm_class = get_algorithm(name)

    def factory(index: int = 0):
        return evaluation_env(algorithm_class, split, pools_to_test(split)[0], task)

    return construct(algorithm_class, algorithm_class.preset("paper"), factory, seed=seed)


def pools_to_test(split: str) -> tuple[str, ...]:
    """The test pools of the split named `split` (`split_test_pools`)."""
    return split_test_pools(load_split(split))


def split_test_pools(split: Split) -> tuple[str, ...]:
    """The split's test pools (the held-out type first, then each training type's unseen robots)."""
    return tuple(pool for pool in split.pools if pool.startswith("test"))


def check_evaluation(split: str, pool: str, trials: int, robots: int, hopper_steps: int = HOPPER_TEST_STEPS) -> None:
    """The ValueError `evaluate_pool` raises for these arguments (an unknown split or pool, a
    count below 1, a trial of more robots than the pool holds), before anything runs."""
    if pool not in load_split(split).pools:
        raise ValueError(f"split {split!r} has pools {list(load_split(split).pools)}, not {pool!r}")
    trial_robots(split, pool, trials, robots)  # the counts and the pool's size
    if hopper_steps < 1:
        raise ValueError(f"hopper steps must be at least 1, got {hopper_steps}")


def evaluate_pool(
    algorithm: Algorithm,
    split: str,
    pool: str,
    task: str,
    *,
    trials: int = 10,
    robots: int = 100,
    seed: int = 0,
    hopper_steps: int = HOPPER_TEST_STEPS,
    progress: Callable[[int, int], None] | None = None,
) -> PoolResult:
    """Runs the protocol on `pool` with `algorithm`'s deterministic agent.

    `progress(done, total)` is called after each episode.
    """
    check_evaluation(split, pool, trials, robots, hopper_steps)
    blocks = trial_robots(split, pool, trials, robots)
    env = evaluation_env(type(algorithm), split, pool, task, hopper_steps)
    return _evaluate(algorithm, env, blocks, split, pool, task, seed, robots, progress)


def evaluate_robots(
    algorithm: Algorithm,
    specs: list[RobotSpec],
    task: str,
    *,
    trials: int = 10,
    robots: int | None = None,
    seed: int = 0,
    hopper_steps: int = HOPPER_TEST_STEPS,
    name: str = "robots",
    progress: Callable[[int, int], None] | None = None,
) -> PoolResult:
    """The protocol on robots from outside the bank (`specs`, e.g. a user's `robots sample`
    folder): `trials` trials of `robots` of them each (default: all of them), in their order,
    wrapping round; the result's split is `name`'s pool. The same reset seeds as `evaluate_pool`."""
    robots = len(specs) if robots is None else robots
    _check_counts(trials, robots)
    if not specs or robots > len(specs):
        raise ValueError(f"{name} holds {len(specs)} robots: a trial of {robots} would repeat some")
    blocks = [tuple(specs[(k * robots + j) % len(specs)] for j in range(robots)) for k in range(trials)]
    definition = get_task(task)
    extra = {"max_episode_steps": hopper_steps} if definition.family == "hopper" else {"mode": "eval"}
    env = definition.make(robot=specs[0], **extra, **UNCHECKED)
    if type(algorithm).hardware is not None:
        from hcp_bench.wrappers import HardwareObservation

        env = HardwareObservation(env, type(algorithm).hardware)
    return _evaluate(algorithm, env, blocks, "robots", name, task, seed, robots, progress)


def _evaluate(algorithm, env, blocks, split: str, pool: str, task: str, seed: int, robots: int, progress) -> PoolResult:
    """Episode j of trial k on robot `blocks[k][j]` (an id of the env's bank, or a spec), from
    reset seed `seed + k * robots + j`; the env is closed at the end."""
    hopper = get_task(task).family == "hopper"
    agent = algorithm.agent(env)
    results, done, total_episodes = [], 0, sum(len(block) for block in blocks)
    try:
        for k, block in enumerate(blocks):
            scores, distances, lengths = [], [], []
            for j, robot in enumerate(block):
                observation, info = env.reset(seed=seed + k * robots + j, options={"robot": robot})
                start, total, steps, finished = info.get("x_position", 0.0), 0.0, 0, False
                while not finished:
                    observation, reward, terminated, truncated, info = env.step(agent.act(observation))
                    total, steps, finished = total + float(reward), steps + 1, terminated or truncated
                scores.append(total if hopper else float(info["is_success"]))
                distances.append(float(info["x_position"] - start if hopper else info["distance"]))
                lengths.append(steps)
                done += 1
                if progress is not None:
                    progress(done, total_episodes)
            mean_distance, mean_length = float(np.mean(distances)), float(np.mean(lengths))
            ids = tuple(r if isinstance(r, str) else r.robot_id for r in block)
            results.append(
                TrialResult(ids, float(np.mean(scores)), mean_distance, mean_length, tuple(distances), tuple(lengths))
            )
    finally:
        env.close()
    return PoolResult(split, pool, task, "return" if hopper else "success", seed, tuple(results))


def read_robot_specs(folder: str | Path) -> list[RobotSpec]:
    """The robots of a folder of spec JSONs (as `hcp-bench robots sample` writes them), in name
    order; a ValueError naming a file that is not one."""
    import json

    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no folder of robot specs at {folder}")
    specs = []
    for path in sorted(folder.glob("*.json")):
        try:
            specs.append(RobotSpec.from_dict(json.loads(path.read_text())))
        except (ValueError, TypeError, KeyError) as error:
            raise ValueError(f"{path} is not a robot spec ({type(error).__name__}: {error})") from error
    if not specs:
        raise ValueError(f"{folder} holds no robot spec (*.json, as `hcp-bench robots sample` writes them)")
    return specs
