"""The command line of records and the campaign: `eval --record`, `finetune --record`,
`campaign status|run` and `leaderboard migrate|publish`. It parses and calls the library."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hcp_bench.cli_common import UserError, episode_progress, pool_list, reading_user_input


def _user_error(message: str) -> Exception:
    return UserError(message)


def board_sha256_of(record: Path) -> str | None:
    """The `record_sha256` that the boards beside `record` (`BOARDS/records/TASK/NAME`) give it,
    if a row names it; a UserError where two rows disagree."""
    from hcp_bench.leaderboard.build import read_rows

    record = Path(record).resolve()
    boards = record.parents[2] if len(record.parents) > 2 and record.parents[1].name == "records" else None
    if boards is None:
        return None
    name = f"records/{record.parent.name}/{record.name}"
    found = set()
    for board in sorted(boards.glob("*.csv")):
        for row in read_rows(board):
            for record_id, digest in zip(row.get("record", "").split(), row.get("record_sha256", "").split()):
                if record_id == name:
                    found.add(digest)
    if len(found) > 1:
        raise _user_error(f"{record}: the boards in {boards} name it with different sha256s")
    return found.pop() if found else None


def eval_record(args: argparse.Namespace) -> None:
    """`hcp-bench eval --record R`: the published policy on pools of a split of its family, or
    on the robots of `--robots-dir`, with no training."""
    from hcp_bench.robots.splits import load_split
    from hcp_bench.runner.evaluation import (
        check_evaluation,
        evaluate_pool,
        evaluate_robots,
        pools_to_test,
        read_robot_specs,
    )
    from hcp_bench.runner.plan import HELD_OUT, split_task
    from hcp_bench.runner.records import RecordMismatch, check_drivable, load_record, record_summary

    record = Path(args.record)
    with reading_user_input((ValueError, FileNotFoundError, RecordMismatch)):
        if args.run_dir is not None or args.algo is not None:
            raise ValueError("give --record, or --run / --algo, not both")
        algorithm, info = load_record(record, device="cpu", expected_sha256=board_sha256_of(record))
        specs = read_robot_specs(args.robots_dir) if args.robots_dir else None
        if specs is not None:
            check_drivable(info, specs)
            task = info["task"]
            pools = [str(args.robots_dir)]
        else:
            split = args.split or info["split"]
            task = split_task(split, args.task or (info["task"] if info["task"] in load_split(split).tasks else None))
            from hcp_bench.envs.tasks import get_task

            if get_task(task).family != get_task(info["task"]).family:
                raise ValueError(f"{record} drives {info['task']} robots; {split}'s {task} is another family")
            named = load_split(split).pool_named
            tests = list(pools_to_test(split))
            pools = [tests[0] if p == HELD_OUT else named(p) for p in pool_list(args.pool)] or tests
            check_drivable(info, [spec for pool in pools for spec in load_split(split).robots(pool)])
        robots = args.robots if args.robots is not None else (min(100, len(specs)) if specs else 100)
        if specs is None:
            for pool in pools:
                check_evaluation(split, pool, args.trials, robots, args.hopper_steps)
    quiet = args.json or args.quiet
    if not quiet:
        print(f"testing {record_summary(record)}", file=sys.stderr, flush=True)
    results = []
    for pool in pools:
        with episode_progress(pool, args.trials * robots, quiet=quiet) as progress:
            if specs is not None:
                result = evaluate_robots(
                    algorithm, specs, task, trials=args.trials, robots=robots, seed=args.seed, name=pool,
                    hopper_steps=args.hopper_steps, progress=progress,
                )  # fmt: skip
            else:
                result = evaluate_pool(
                    algorithm, split, pool, task, trials=args.trials, robots=robots, seed=args.seed,
                    hopper_steps=args.hopper_steps, progress=progress,
                )  # fmt: skip
        results.append(result)
        if not args.json:
            print(result.summary(), flush=True)
    if args.json:
        data = {"algorithm": algorithm.name, "record": str(record), "results": [r.to_dict() for r in results]}
        print(json.dumps(data, indent=2))


def finetune_run_directory(args: argparse.Namespace) -> Path:
    """The run directory `finetune` starts from: `--run`, or `--record` made into one under `--out`."""
    from hcp_bench.runner.records import RecordMismatch, materialize_record, verify_record

    if (args.run_dir is None) == (args.record is None):
        raise _user_error("give --run DIR or --record R (one of them)")
    if args.run_dir is not None:
        return Path(args.run_dir)
    with reading_user_input((ValueError, FileNotFoundError, RecordMismatch)):
        verify_record(Path(args.record), board_sha256_of(Path(args.record)))
        return materialize_record(Path(args.record), Path(args.out))


# -- campaign ---------------------------------------------------------------------------------


def _campaign_status(args: argparse.Namespace) -> None:
    from hcp_bench.campaign.plan import load_plan
    from hcp_bench.campaign.state import RECORDED, campaign_states

    with reading_user_input():
        plan = load_plan(args.plan)
    states = campaign_states(plan, Path(args.boards), Path(args.runs))
    width = max(len(s.cell.id) for s in states)
    print(f"{'cell':<{width}}  {'finding':<18} {'state':<12} {'expected':>9} {'spent':>7}  detail")
    for s in states:
        detail = s.detail if s.state != RECORDED else Path(s.detail).name
        print(
            f"{s.cell.id:<{width}}  {s.cell.finding:<18} {s.state:<12} {s.expected_hours:>7.1f} h "
            f"{s.spent_hours:>5.1f} h  {detail}"
        )
    left = [s for s in states if s.state != RECORDED]
    hours = sum(s.expected_hours - s.spent_hours for s in left if s.expected_hours > s.spent_hours)
    print(f"{len(states) - len(left)} of {len(states)} cells recorded; about {hours:.0f} core-hours left")


def _campaign_run(args: argparse.Namespace) -> None:
    from hcp_bench.campaign.plan import load_plan
    from hcp_bench.campaign.run import run_campaign

    with reading_user_input():
        plan = load_plan(args.plan)
        only = {name.strip() for name in args.cells.split(",")} if args.cells else None
        for cell_id in only or ():
            plan.cell(cell_id)
        if args.hours <= 0:
            raise ValueError(f"--hours {args.hours}: expected more than 0")
    outcomes = run_campaign(
        plan,
        Path(args.boards),
        Path(args.runs),
        workers=args.workers,
        hours=args.hours,
        only=only,
        report=lambda line: print(line, flush=True),
    )
    recorded = [cell for cell, outcome in outcomes.items() if outcome == "recorded"]
    print(f"{len(recorded)} cells recorded: commit {args.boards}/ (records, stages, boards)" if recorded else "")


# -- leaderboard ------------------------------------------------------------------------------


def _leaderboard_migrate(args: argparse.Namespace) -> None:
    from hcp_bench.leaderboard.migrations import migrate_boards, migrate_run_directory

    changes = migrate_boards(Path(args.boards))
    for board, (renamed, archived) in changes.items():
        print(f"{args.boards}/{board}: {renamed} rows renamed, {archived} archived")
    if args.runs:
        for run_json in sorted(Path(args.runs).glob("**/run.json")):
            if migrate_run_directory(run_json.parent):
                print(f"{run_json.parent}: renamed")
    if not changes:
        print(f"{args.boards}: nothing to migrate")


def _leaderboard_publish(args: argparse.Namespace) -> None:
    from hcp_bench.leaderboard.build import build
    from hcp_bench.runner.records import RECORDS, publish_record

    with reading_user_input():
        record = publish_record(Path(args.run_dir), Path(args.boards))
    print(record)
    for task, path in sorted(build(Path(args.boards) / RECORDS, Path(args.boards)).items()):
        print(f"{task}: {path}")


def _leaderboard_report(args: argparse.Namespace) -> None:
    from hcp_bench.campaign.plan import load_plan
    from hcp_bench.leaderboard.report import write_report

    with reading_user_input():
        plan = load_plan(args.plan)
        if not Path(args.out).parent.is_dir():
            raise ValueError(f"--out {args.out}: no directory {Path(args.out).parent}")
        readme = Path(args.readme) if args.readme else None
        if readme is not None and not readme.is_file():
            raise FileNotFoundError(f"--readme {readme}: no such file")
        written = write_report(plan, Path(args.boards), Path(args.out), readme)
    for path in written:
        print(path)


def add_parsers(commands, board) -> None:
    """The campaign's commands, and the leaderboard's `migrate` and `publish`."""
    campaign = commands.add_parser("campaign", help="the reproduction plan: its cells' state, and run them")
    campaign = campaign.add_subparsers(dest="action", required=True)
    status = campaign.add_parser("status", help="each cell of the plan: recorded, partly done or to do")
    run = campaign.add_parser("run", help="work through the cells not yet recorded, stopping before --hours are up")
    for parser in (status, run):
        parser.add_argument("--plan", default="leaderboards/plan.toml", help="the plan")
        parser.add_argument("--boards", default="leaderboards", help="folder of the boards, records and stages")
        parser.add_argument("--runs", default="runs/campaign", help="folder of the cells' run directories")
    status.set_defaults(run=_campaign_status)
    run.add_argument("--workers", type=int, default=2, help="cells run side by side (one core each)")
    run.add_argument("--hours", type=float, required=True, help="stop cleanly before this many hours are up")
    run.add_argument("--cells", help="only these cells (comma-separated ids, as `campaign status` lists them)")
    run.set_defaults(run=_campaign_run)

    migrate = board.add_parser("migrate", help="apply algorithm renames to the boards (and run directories)")
    migrate.add_argument("--boards", default="leaderboards", help="folder of the boards")
    migrate.add_argument("--runs", help="also rename the run directories under this folder")
    migrate.set_defaults(run=_leaderboard_migrate)
    report = board.add_parser("report", help="write the results page (and the README's results table)")
    report.add_argument("--plan", default="leaderboards/plan.toml", help="the plan")
    report.add_argument("--boards", default="leaderboards", help="folder of the boards and records")
    report.add_argument("--out", default="docs/results.md", help="the page to write")
    report.add_argument("--readme", default="README.md", help="the README whose results section to fill ('' for none)")
    report.set_defaults(run=_leaderboard_report)
    publish = board.add_parser("publish", help="publish a finished run as a record and rebuild the boards from records")
    publish.add_argument("--run", dest="run_dir", required=True, help="a finished run directory")
    publish.add_argument("--boards", default="leaderboards", help="folder of the boards and records")
    publish.set_defaults(run=_leaderboard_publish)
