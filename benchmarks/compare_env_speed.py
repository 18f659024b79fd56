"""Env steps per second of this working tree against another commit, measured side by side.

    python benchmarks/compare_env_speed.py BASELINE_REV [--steps 2000] [--rounds 2]

The baseline commit is checked out into a temporary git worktree; `benchmarks/env_speed.py`
of each tree then runs in a subprocess that imports that tree's `hcp_bench`, the two
alternating for `--rounds` rounds, so that both see the same machine load. It prints each
env's best steps per second for both trees and the ratio baseline / this tree (above 1: this
tree is slower).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def env_rates(tree: Path, steps: int) -> dict[str, float]:
    """Runs `tree`'s env_speed.py with `tree` first on the path; env id -> env steps/s."""
    environment = {**os.environ, "PYTHONPATH": str(tree)}
    output = subprocess.run(
        [sys.executable, str(tree / "benchmarks" / "env_speed.py"), "--steps", str(steps)],
        env=environment,
        cwd=tree,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    rates = {}
    for line in output.splitlines():
        fields = line.split()
        if fields and fields[0].startswith("hcp_bench/"):
            rates[fields[0]] = float(fields[1])
    return rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("baseline", help="git revision to compare against (e.g. HEAD or a commit)")
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        worktree = Path(folder) / "baseline"
        subprocess.run(["git", "worktree", "add", "--detach", str(worktree), args.baseline], cwd=ROOT, check=True)
        try:
            best: dict[str, dict[str, float]] = {"baseline": {}, "this tree": {}}
            for round_ in range(args.rounds):
                for name, tree in (("baseline", worktree), ("this tree", ROOT)):
                    for env_id, rate in env_rates(tree, args.steps).items():
                        best[name][env_id] = max(rate, best[name].get(env_id, 0.0))
                print(f"round {round_ + 1}/{args.rounds} done", file=sys.stderr)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(worktree)], cwd=ROOT, check=True)
    print(f"baseline: {args.baseline}")
    print(f"{'env':28s} {'baseline steps/s':>17s} {'this tree steps/s':>18s} {'cost ratio':>11s}")
    for env_id, baseline_rate in best["baseline"].items():
        rate = best["this tree"][env_id]
        print(f"{env_id:28s} {baseline_rate:17.0f} {rate:18.0f} {baseline_rate / rate:11.2f}")


if __name__ == "__main__":
    main()
