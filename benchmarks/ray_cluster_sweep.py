"""One sweep on a two-node Ray cluster started on this machine, against `--backend local`.

    python benchmarks/ray_cluster_sweep.py [--algos hcp-e,ddpg-her] [--splits reacher-E] [--seeds 0-1]

Starts a Ray cluster of two nodes with one CPU each (`ray.cluster_utils.Cluster`: a head and a
second raylet, joined over loopback as `ray start --address` would join them), runs
`hcp-bench sweep --backend ray --address ...` on it, then the same sweep with `--backend local
--workers 2`, each into a fresh folder, and prints both wall times and their ratio. The runs
are `smoke` runs (10 episodes, validated and tested), so the figure is mostly what each
backend costs around short runs.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed_sweep(arguments: list[str], out: Path) -> float:
    command = [sys.executable, "-m", "hcp_bench", "sweep", *arguments, "--out", str(out / "runs")]
    started = time.perf_counter()
    subprocess.run([*command, "--boards", str(out / "boards")], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algos", default="hcp-e,ddpg-her")
    parser.add_argument("--splits", default="reacher-E")
    parser.add_argument("--seeds", default="0-1")
    args = parser.parse_args()
    work = ["--algos", args.algos, "--splits", args.splits, "--seeds", args.seeds, "--preset", "smoke"]
    os.environ["RAY_worker_niceness"] = "0"  # inherited by both raylets' workers
    from ray.cluster_utils import Cluster

    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        start_up = time.perf_counter() - started
        try:
            on_ray = timed_sweep([*work, "--backend", "ray", "--address", cluster.address], Path(folder) / "ray")
        finally:
            cluster.shutdown()
        local = timed_sweep([*work, "--backend", "local", "--workers", "2"], Path(folder) / "local")
    runs = len(args.algos.split(",")) * len(args.splits.split(",")) * len(range(*_seed_range(args.seeds)))
    print(f"{runs} smoke runs ({' '.join(work)})")
    print(f"two-node Ray cluster (1 CPU each, started in {start_up:.1f} s): {on_ray:.1f} s")
    print(f"--backend local --workers 2: {local:.1f} s; Ray / local {on_ray / local:.2f}")


def _seed_range(seeds: str) -> tuple[int, int]:
    if "-" in seeds:
        low, high = seeds.split("-")
        return int(low), int(high) + 1
    return 0, len(seeds.split(","))


if __name__ == "__main__":
    main()
