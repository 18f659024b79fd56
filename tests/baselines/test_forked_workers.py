"""PPO's actor processes and DDPG+HER's overlap explorer end when the process that forked
them is killed: before, each kept a copy of its pipe's other end and waited on it forever."""

import os
import signal
import subprocess
import sys
import time

FORKS_AND_WAITS = """
import time
from hcp_baselines.ddpg_her.collector import EpisodeProcess
from hcp_baselines.ppo.rollout import ActorPool
from hcp_bench.algorithms import get_algorithm
from hcp_bench.runner.train import training_env_factory

ppo = get_algorithm("ppo")
pool = ActorPool(training_env_factory(ppo, "hopper", "hopper"), actors=2, workers=2, seed=0)
ddpg = get_algorithm("ddpg-her")
algorithm = ddpg(ddpg.preset("smoke"), training_env_factory(ddpg, "reacher-E", "reacher"), seed=0)
explorer = EpisodeProcess(algorithm)
print(*(process.pid for process in pool.processes + [explorer.process]), flush=True)
time.sleep(300)
"""


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        with open(f"/proc/{pid}/stat") as stat:  # a zombie has ended, whoever reaps it
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:  # reaped meanwhile
        return False


def test_forked_workers_end_when_their_parent_is_killed():
    parent = subprocess.Popen([sys.executable, "-c", FORKS_AND_WAITS], stdout=subprocess.PIPE, text=True)
    try:
        children = [int(pid) for pid in parent.stdout.readline().split()]
        assert len(children) == 3 and all(alive(pid) for pid in children)
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait()
    deadline = time.monotonic() + 20
    while any(alive(pid) for pid in children) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [pid for pid in children if alive(pid)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"forked workers {left} outlived the process that forked them"
