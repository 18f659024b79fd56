"""What loading a new robot at reset costs, against the episode it starts: xacro against the compiled templates.

    python benchmarks/reset_speed.py [--robots 20] [--pool test:E] [--split reacher-E]

Every reset of a training or test env loads a new robot: its URDF is rendered (once; the
Pinocchio model's text, without the armature rotors, is cut from it), written to a file,
loaded by PyBullet, and the motors are set up. This script times the resets of `--robots`
robots of a pool in one process, cold as on a fresh machine (nothing rendered or written
before: the URDF files go to a new folder), two ways:

- before: xacro renders each robot (`hcp_bench.robots.urdf._run_xacro`);
- after: the templates compiled once per process (`hcp_bench.robots.xacro_program`), the
  compiling included (one xacro run for the pool's type and tool, paid by the first reset);

and a 200-step zero-action reacher episode on the same robots, the reference, so that the
ratios do not depend on the machine. It also says how much of a reset is PyBullet's
`loadURDF`, which neither way changes (about half of it converts the visual shapes).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from contextlib import contextmanager

import numpy as np

from hcp_bench.envs.tasks import UNCHECKED, get_task
from hcp_bench.robots import urdf
from hcp_bench.robots.splits import load_split
from hcp_bench.sim import loading


def reset_seconds(env, robots) -> list[float]:
    """Seconds of each reset that switches to one of `robots`, with nothing rendered or written before."""
    urdf._render.cache_clear()
    urdf._compiled_template.cache_clear()
    seconds = []
    with tempfile.TemporaryDirectory() as folder, _temporary_files_in(folder):
        for j, robot in enumerate(robots):
            start = time.perf_counter()
            env.reset(seed=j, options={"robot": robot})
            seconds.append(time.perf_counter() - start)
    return seconds


def episode_seconds(env, robots) -> float:
    """Mean seconds per 200-step zero-action episode on `robots` (resets not counted)."""
    total = 0.0
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    for j, robot in enumerate(robots):
        env.reset(seed=j, options={"robot": robot})
        start = time.perf_counter()
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        total += time.perf_counter() - start
    return total / len(robots)


@contextmanager
def _temporary_files_in(folder: str):
    saved = tempfile.tempdir
    tempfile.tempdir = folder  # where `write_urdf` puts the URDF files by default
    try:
        yield
    finally:
        tempfile.tempdir = saved


@contextmanager
def _rendering_with(render_text):
    saved = urdf._render_text
    urdf._render_text = render_text
    try:
        yield
    finally:
        urdf._render_text = saved


@contextmanager
def _timing_load_urdf(seconds: list[float]):
    """Adds the seconds of each PyBullet `loadURDF` to `seconds`."""
    load = loading.pybullet.loadURDF

    def timed(*args, **kwargs):
        start = time.perf_counter()
        try:
            return load(*args, **kwargs)
        finally:
            seconds.append(time.perf_counter() - start)

    loading.pybullet.loadURDF = timed
    try:
        yield
    finally:
        loading.pybullet.loadURDF = load


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=20)
    parser.add_argument("--pool", default="test:E")
    parser.add_argument("--split", default="reacher-E")
    args = parser.parse_args()
    robots = [spec.robot_id for spec in load_split(args.split).robots(args.pool)[: args.robots]]
    env = get_task("reacher").make(split=args.split, pool=args.pool, mode="eval", **UNCHECKED)
    env.reset(seed=0, options={"robot": robots[-1]})  # imports and first-use costs out of the way
    with _rendering_with(urdf._run_xacro):
        before = reset_seconds(env, robots)
    load_urdf: list[float] = []
    with _rendering_with(urdf._compiled_text), _timing_load_urdf(load_urdf):
        after = reset_seconds(env, robots)
    episode = episode_seconds(env, robots)
    env.close()

    def cell(seconds: float) -> str:
        return f"{seconds * 1e3:6.1f} ms = {seconds / episode:5.3f} ep"

    print(f"{len(robots)} robots of {args.split} {args.pool}, cold (nothing rendered or written before)")
    print(f"a 200-step zero-action episode: {episode * 1e3:.1f} ms (ep)")
    print(f"{'reset':26s}{'before (xacro)':>24s}{'after (compiled)':>24s}")
    rows = {
        f"mean of {len(robots)}": (np.mean(before), np.mean(after)),
        "first (after: compiles)": (before[0], after[0]),
        f"mean of the other {len(robots) - 1}": (np.mean(before[1:]), np.mean(after[1:])),
    }
    for name, (old, new) in rows.items():
        print(f"{name:26s}{cell(old):>24s}{cell(new):>24s}")
    print(f"of a reset after, PyBullet's loadURDF: {cell(float(np.mean(load_urdf)))}")


if __name__ == "__main__":
    main()
