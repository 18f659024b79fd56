"""hcp-bench: a benchmark for cross-robot transfer in reinforcement learning.

Re-implements *Hardware Conditioned Policies* (Chen, Murali, Gupta, NeurIPS 2018) on PyBullet:
randomised robot families rendered from xacro templates, frozen held-out robot splits and the
hardware encodings that condition a policy on its robot.
"""

__version__ = "0.1.0"

from hcp_bench.envs.registration import register_envs as _register_envs

_register_envs()


def evaluate(agent, split: str, pool: str, trials: int = 10, robots: int = 100, task: str | None = None, seed: int = 0):
    """Scores `agent` on `pool` of `split` as `hcp-bench eval` does (`trials` blocks of `robots`
    robots of the pool's frozen order, an episode each, reset seeds from `seed`) and returns the
    `hcp_bench.runner.evaluation.PoolResult` (`.mean`, `.std`, `.summary()`).

    `agent`: an `hcp_bench.algorithms.Algorithm` (trained, loaded or just built), or any object
    with `act(observation) -> action` and, if its observations need the robot's hardware, a
    `hardware` attribute naming the `HardwareObservation` kind (`"kinematic"`, ...). `task`: the
    split's task, for a split with several (by default its only one). For a notebook: nothing is
    written, and nothing needs to be registered or installed.
    """
    from hcp_bench.algorithms import Algorithm
    from hcp_bench.runner.evaluation import evaluate_pool
    from hcp_bench.runner.plan import check_family, split_task

    task = split_task(split, task)
    if isinstance(agent, Algorithm):
        check_family(type(agent), task)
    elif callable(getattr(agent, "act", None)):
        agent = _acting(agent)
    else:
        raise TypeError(f"evaluate: expected an Algorithm or an object with act(observation), got {agent!r}")
    return evaluate_pool(agent, split, pool, task, trials=trials, robots=robots, seed=seed)


def _acting(policy):
    """`policy` (an object with `act`) as `evaluate_pool` takes an algorithm: its class says the
    hardware its observations need, and `agent(env)` is `policy` itself."""

    class Acting:
        hardware = getattr(policy, "hardware", None)

        def agent(self, env):
            return policy

    return Acting()
