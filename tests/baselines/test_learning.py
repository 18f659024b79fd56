"""The learning targets of issue 11, at their budgets (slow: about an hour a seed on one core).

    python -m pytest -m slow tests/baselines/test_learning.py -rP   # -rP: each seed's scores

The setups are `benchmarks/learning_single_robot.py`'s (the calibration robot and its 20 fixed
goals; the nominal hopper and its 10 seeded episodes); each test evaluates the deterministic
policy as that script does and stops as soon as the target is reached.
"""

import pytest

from benchmarks.learning_single_robot import env_factory, evaluate
from hcp_bench.algorithms import Budget, get_algorithm


def _reaches(name: str, task: str, target: float, budget: int, every: int, seed: int = 0) -> list[float]:
    algorithm_class = get_algorithm(name)
    algorithm = algorithm_class(algorithm_class.preset("cpu"), env_factory(algorithm_class, task), seed=seed)
    evaluation_env = env_factory(algorithm_class, task, mode="eval")()
    scores = []
    done = 0
    while done < budget and (not scores or scores[-1] < target):
        algorithm.train(Budget(steps=every) if task == "hopper" else Budget(episodes=every))
        done = algorithm.steps if task == "hopper" else algorithm.episodes
        scores.append(evaluate(algorithm.agent(evaluation_env), evaluation_env, task)[0])
    if hasattr(algorithm, "close"):
        algorithm.close()
    return scores


@pytest.mark.slow
def test_ddpg_her_reaches_80_percent_of_the_calibration_goals_within_3000_episodes_on_2_of_3_seeds():
    """Seeds 0, 1 and 2 in turn, until two have reached the target or two have not."""
    reached = {}
    for seed in (0, 1, 2):
        scores = _reaches("ddpg-her", "reacher", target=0.8, budget=3000, every=100, seed=seed)
        print(f"ddpg-her seed {seed}: success every 100 episodes {scores}")  # pytest -rP shows them
        reached[seed] = max(scores)
        if sum(score >= 0.8 for score in reached.values()) == 2 or sum(s < 0.8 for s in reached.values()) == 2:
            break
    assert sum(score >= 0.8 for score in reached.values()) >= 2, reached


@pytest.mark.slow
def test_ppo_reaches_a_return_of_1500_on_the_nominal_hopper_within_a_million_steps():
    scores = _reaches("ppo", "hopper", target=1500.0, budget=1_000_000, every=49_152)
    print(f"ppo: mean return every 49,152 steps {scores}")
    assert max(scores) >= 1500.0, scores
