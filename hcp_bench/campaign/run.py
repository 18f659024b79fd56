"""`hcp-bench campaign run`: the plan's cells not yet recorded, `workers` at a time, until done
or until the hours given are nearly up.

Each cell runs in a process of its own (`python -m hcp_bench.campaign.worker`), as resumable
steps: a training cell trains (from its run folder, else from its stage record, else from the
start), writing a stage record every `STAGE_EVERY` episodes (or `STAGE_EVERY_STEPS` steps) and
after every tested pool, then tests each pool of its final test, then publishes its record and
rebuilds the boards from the records. A cell that reads another's record (eval, adapt,
finetune) waits until that one is recorded. Before the deadline each worker stops at its next
checkpoint (or between two test pools), with everything written; at the deadline a worker
still running is interrupted (Ctrl-C: it goes on from its last checkpoint). A cell that fails
is reported, and the others go on.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

from hcp_bench.campaign.plan import Cell, Plan
from hcp_bench.campaign.state import RECORDED, campaign_states

MARGIN_SECONDS = 20 * 60
"""How long before the deadline a worker stops starting what it may not finish: the next
training chunk's checkpoint or a test pool can take this long on the peg."""


def cells_to_run(plan: Plan, boards: Path, runs: Path, only: set[str] | None = None) -> list[Cell]:
    """The cells not yet recorded, in the plan's order (`only`: these ids)."""
    states = campaign_states(plan, boards, runs)
    return [s.cell for s in states if s.state != RECORDED and (only is None or s.cell.id in only)]


def waits_for(cell: Cell, plan: Plan) -> list[Cell]:
    """The cells whose records `cell` reads (none for a training cell)."""
    if cell.kind == "train":
        return []
    wanted = cell.record_of.get("finding")
    findings = set(wanted) if isinstance(wanted, list) else {wanted}
    return [
        other
        for other in plan.cells
        if other.kind == "train"
        and other.finding in findings
        and other.algorithm == cell.record_of.get("algorithm")
        and other.seed == cell.seed
    ]


def run_campaign(
    plan: Plan,
    boards: Path,
    runs: Path,
    *,
    workers: int = 2,
    hours: float = 1.0,
    only: set[str] | None = None,
    report: Callable[[str], None] = print,
    poll_seconds: float = 5.0,
    margin_seconds: float = MARGIN_SECONDS,
) -> dict[str, str]:
    """Runs the cells left until all are done or the deadline; cell id -> outcome (`recorded`,
    `stopped`, `failed: ...`, `waiting`)."""
    deadline = time.time() + hours * 3600
    pending = cells_to_run(plan, boards, runs, only)
    outcomes: dict[str, str] = {}
    running: dict[str, tuple[subprocess.Popen, Cell]] = {}
    until = time.strftime("%H:%M", time.localtime(deadline))
    report(f"campaign: {len(pending)} cells left; {workers} workers until {until}")
    try:
        while pending or running:
            for cell_id, (process, cell) in list(running.items()):
                code = process.poll()
                if code is None:
                    continue
                del running[cell_id]
                outcomes[cell_id] = _outcome(code, cell, boards)
                report(f"{cell_id}: {outcomes[cell_id]}")
            if time.time() > deadline and running:  # the hours are up: what runs stops at once
                _interrupt(running, report)
                for cell_id, (process, cell) in list(running.items()):
                    outcomes[cell_id] = _outcome(process.returncode, cell, boards)
                    report(f"{cell_id}: {outcomes[cell_id]}")
                running.clear()
            startable = deadline - time.time() > margin_seconds
            while startable and pending and len(running) < workers:
                ready = next((c for c in pending if _ready(c, plan, boards, runs, outcomes)), None)
                if ready is None:
                    break
                pending.remove(ready)
                running[ready.id] = (_start(ready, plan, boards, runs, deadline - margin_seconds / 2), ready)
                report(f"{ready.id}: started")
            if not running and (not startable or not any(_ready(c, plan, boards, runs, outcomes) for c in pending)):
                for cell in pending:
                    outcomes.setdefault(cell.id, "waiting" if startable else "not started (the deadline is near)")
                break
            time.sleep(poll_seconds)
    except KeyboardInterrupt:
        for process, _ in running.values():
            process.terminate()
        for process, _ in running.values():
            process.wait()
        raise
    return outcomes


def _interrupt(running: dict[str, tuple[subprocess.Popen, Cell]], report, grace: float = 120.0) -> None:
    """Ctrl-C to every worker (a run's files are consistent at any moment: it goes on from its
    last checkpoint), then, after `grace` seconds, the end."""
    for cell_id, (process, _) in running.items():
        report(f"{cell_id}: the hours are up; interrupting it")
        process.send_signal(signal.SIGINT)
    for process, _ in running.values():
        try:
            process.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _ready(cell: Cell, plan: Plan, boards: Path, runs: Path, outcomes: dict[str, str]) -> bool:
    from hcp_bench.campaign.state import cell_state

    needed = waits_for(cell, plan)
    return all(cell_state(other, plan, boards, runs).state == RECORDED for other in needed)


def _start(cell: Cell, plan: Plan, boards: Path, runs: Path, deadline: float) -> subprocess.Popen:
    log = Path(runs) / cell.id / "campaign.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    command = [
        sys.executable,
        "-m",
        "hcp_bench.campaign.worker",
        cell.id,
        "--plan",
        str(plan.path),
        "--boards",
        str(boards),
        "--runs",
        str(runs),
        "--deadline",
        str(deadline),
    ]
    with log.open("a") as stream:
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}  # its log as it goes
        return subprocess.Popen(command, stdout=stream, stderr=subprocess.STDOUT, env=env)


STOPPED = 3
"""A worker's exit status when it stopped at the deadline with its cell not yet recorded."""


def _outcome(code: int, cell: Cell, boards: Path) -> str:
    if code == 0:
        return RECORDED
    if code == STOPPED:
        return "stopped at the deadline (it goes on from where it stopped)"
    return f"failed (exit {code}; see its campaign.log)"
