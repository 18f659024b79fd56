"""The `hcp-bench` command line. It parses arguments and calls the library; no logic lives here."""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
from pathlib import Path

from hcp_bench.cli_common import UserError, reading_user_input
from hcp_bench.cli_common import episode_progress as _episode_progress
from hcp_bench.cli_common import pool_list as _pool_list
from hcp_bench.robots.export import EXPORT_FORMATS
from hcp_bench.robots.types import ROBOT_TYPES
from hcp_bench.robots.urdf import TOOLS
from hcp_bench.runner.invocation import command_line, recording

GRID_TYPES = ("A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "fetch_like", "hopper")


def _robots_sample(args: argparse.Namespace) -> None:
    from hcp_bench.robots.export import export_robot
    from hcp_bench.robots.sampling import sample_robots
    from hcp_bench.sim.settings import PhysicsSettings

    if args.count < 1:
        raise UserError(f"--count {args.count}: expected 1 or more robots")
    with reading_user_input():
        specs = sample_robots(args.type, args.count, args.seed)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for spec in specs:
        suffix, text = export_robot(spec, args.format, args.tool, time_step=PhysicsSettings().time_step)
        (out / f"{spec.robot_id}{suffix}").write_text(text)
        (out / f"{spec.robot_id}.json").write_text(json.dumps(spec.to_dict(), indent=2) + "\n")
        print(out / spec.robot_id)


def _robots_encode(args: argparse.Namespace) -> None:
    from hcp_bench.encoding import KINEMATIC_VARIANTS, encode, kinematic_encoding
    from hcp_bench.robots.spec import RobotSpec

    path = Path(args.file)
    if not path.is_file():
        raise UserError(f"no such file: {path}")
    if path.suffix == ".json":
        try:  # not JSON, or not a robot spec
            spec = RobotSpec.from_dict(json.loads(path.read_text()))
        except ValueError as error:
            raise UserError(f"{path}: {error}") from error
        vector = encode(spec, args.kind, tool=args.tool)
    elif args.kind in KINEMATIC_VARIANTS:
        with reading_user_input():  # a URDF that is not a serial chain, an unknown --ee-link
            vector = kinematic_encoding(path, variant=args.kind, ee_link=args.ee_link)
    else:
        raise UserError(f"--kind {args.kind} needs a robot spec (.json); a URDF only gives kinematic encodings")
    print(json.dumps({"kind": args.kind, "dim": len(vector), "vector": [float(v) for v in vector]}))


def _robots_show(args: argparse.Namespace) -> None:
    from hcp_bench.robots.bank import load_bank
    from hcp_bench.sim.render import render_grid, render_robot, save_png

    _check_image_path(Path(args.out))
    bank = load_bank()
    if args.grid:
        groups = [bank.group(f"{kind}/train") for kind in GRID_TYPES]
        count = min(len(group) for group in groups)
        if not 0 <= args.index < count:
            raise UserError(f"--index {args.index}: --grid draws robots 0..{count - 1} of each type")
        image = render_grid([group[args.index] for group in groups], tool=args.tool)
    else:
        group = bank.group(f"{args.type}/{args.pool}")
        if not 0 <= args.index < len(group):
            raise UserError(f"--index {args.index}: group {args.type}/{args.pool} has robots 0..{len(group) - 1}")
        image = render_robot(group[args.index], args.tool)
    print(save_png(image, args.out))


IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
"""What `robots show --out` writes (PIL reads many more, `.psd` among them, but writes an RGB
picture as these)."""


def _check_image_path(path: Path) -> None:
    """An image file name of IMAGE_EXTENSIONS, in a directory that exists."""
    if path.suffix.lower() not in IMAGE_EXTENSIONS:
        raise UserError(
            f"--out {path}: name an image file ({', '.join(IMAGE_EXTENSIONS)}); "
            f"{path.suffix or 'no extension'} is not one"
        )
    if not path.parent.is_dir():
        raise UserError(f"--out {path}: no directory {path.parent} (create it first)")


def _algos_list(args: argparse.Namespace) -> None:
    from hcp_bench.algorithms import algorithm_table

    with reading_user_input():  # an algorithm registered twice (by the installed packages)
        rows = algorithm_table()
    table = [("NAME", "DISTRIBUTION", "VERSION", "TASKS", "CONDITIONS ON")]
    for row in rows:  # a broken plug-in is listed, with why, and breaks nothing else
        tasks, conditions_on = ",".join(row["tasks"]), row["conditions_on"]
        if row["broken"]:
            tasks, conditions_on = "(broken)", f"broken: {row['broken']}"
        table.append((row["name"], row["distribution"], row["version"], tasks, conditions_on))
    widths = [max(len(line[column]) for line in table) for column in range(4)]
    for line in table:
        print("  ".join(f"{cell:{width}s}" for cell, width in zip(line, widths)) + f"  {line[4]}")


def _algos_show(args: argparse.Namespace) -> None:
    import dataclasses

    from hcp_bench.algorithms import get_algorithm, registrations, supported_tasks
    from hcp_bench.algorithms.config import config_fields, setting_text

    with reading_user_input():  # an unknown or broken algorithm, one registered twice
        algorithm = get_algorithm(args.name)
        registration = registrations()[args.name]
    hardware = "none (the task's observations only)"
    if algorithm.hardware is not None:
        hardware = f"{algorithm.hardware} (what HardwareObservation adds to the task's observations)"
    print(f"{algorithm.name}  ({registration.distribution} {registration.version}, {registration.target})")
    print(f"  conditions on: {algorithm.conditions_on}")
    print(f"  hardware:      {hardware}")
    print(f"  tasks:         {', '.join(supported_tasks(algorithm))} ({' and '.join(algorithm.families)} robots)")
    print(f"  learns:        {'yes' if algorithm.learns else 'no: evaluated without training'}")
    presets = dict(algorithm.presets)
    if not presets:
        print("  presets:       none: every --preset runs its config's defaults")
    else:
        print(f"  presets:       {', '.join(presets)} (hcp-bench run --preset NAME)")
    config = algorithm.Config
    fields = config_fields(config, presets) if dataclasses.is_dataclass(config) else []
    if not fields:
        print(f"  config:        {config.__name__}, with nothing to set")
        return
    print(f"  config:        {config.__name__} (hcp-bench run --set FIELD=VALUE, VALUE read as its type)")
    table = [("FIELD", "TYPE", "DEFAULT", *presets)]
    for field in fields:
        values = [setting_text(field.presets[name]) for name in presets]
        table.append((field.name, field.type, setting_text(field.default), *values))
    widths = [max(len(line[column]) for line in table) for column in range(len(table[0]))]
    for line in table:
        print("    " + "  ".join(f"{cell:{width}s}" for cell, width in zip(line, widths)).rstrip())


TEST_POLICY_CHOICES = ("last", "best-val")
"""`hcp_bench.runner.plan.TEST_POLICIES`, without importing the runner to build the parser."""
TEST_POLICY_HELP = (
    "which policy the final test tests: last, the one at the end of the budget, or best-val, the "
    "checkpoint of the best validation row, as the authors test theirs (default: the preset's, last)"
)

RUN_SETTINGS = ("algo", "split", "task", "preset", "episodes", "steps", "seed", "set", "eval_every", "val_robots")
RUN_SETTINGS += ("zero_shot", "test_policy", "out")
"""`run`'s options that make a run: `--resume` takes them from the run (only --device, where it
goes on, --test-workers and --quiet apply), so they must be left at their defaults (`args.unset`)."""


def _run(args: argparse.Namespace) -> None:
    from hcp_bench.algorithms import Budget, get_algorithm
    from hcp_bench.runner import RunRequest, plan_run, run_training
    from hcp_bench.runner.plan import PROTOCOLS, CannotRun, default_budget, split_task
    from hcp_bench.runner.rundir import RUN_INFO, RunBusy, RunExists
    from hcp_bench.runner.train import continue_run, reopen

    def interrupted(directory: Path) -> Interrupted:
        """Ctrl-C: the run's files are consistent (each row before its checkpoint), so it goes on from there."""
        if not (directory / RUN_INFO).is_file():
            return Interrupted(f"interrupted before {directory} held a run: nothing to resume")
        return Interrupted(f"interrupted; go on with: {command_line(['run', '--resume', str(directory)])}")

    if args.test_workers is None:  # two where two cores are free and the pools are worth it
        args.test_workers = _default_test_workers(args)
    if args.resume is not None:
        given = [f"--{name.replace('_', '-')}" for name, unset in args.unset.items() if getattr(args, name) != unset]
        if given:
            raise UserError(f"--resume goes on as the run's run.json says; {', '.join(given)} cannot change it")
        try:
            with reading_user_input():  # a missing or broken run directory, a device this machine lacks
                try:
                    reopened = reopen(args.resume, device=args.device, test_workers=args.test_workers)
                except RunExists as error:  # finished
                    raise UserError(str(error)) from error
            try:
                continue_run(reopened, bar=_show_bar(args))  # what fails from here on is not the user's
            except RunBusy as error:  # another process runs it: checked before anything is written
                raise UserError(str(error)) from error
        except BaseException as error:
            if not Interrupted.by(error):
                raise
            raise interrupted(Path(args.resume)) from None
        return
    if args.algo is None or args.split is None:
        raise UserError("give --algo and --split, or --resume DIR")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out} is a file: name the folder the run directories are written in")
    if (out / RUN_INFO).is_file():
        raise UserError(
            f"--out {out} is a run directory itself: name the folder that holds run directories "
            f"(such as {out.parent}), or go on with this run with --resume {out}"
        )
    with reading_user_input():  # an unknown algorithm, split, task or preset; a bad budget
        budget = Budget(episodes=args.episodes) if args.episodes is not None else None
        budget = Budget(steps=args.steps) if args.steps is not None else budget
        if budget is None:  # the preset's, whose unit --eval-every counts in (steps on the hopper)
            budget = default_budget(get_algorithm(args.algo), args.preset, split_task(args.split, args.task))
        if any(v is not None and v < 1 for v in (args.eval_every, args.val_robots)):
            raise ValueError("--eval-every and --val-robots must be at least 1")
        unit = "every_steps" if budget.steps is not None else "every_episodes"
        zero_shot = _pool_list(args.zero_shot) or None
        protocol = PROTOCOLS[args.preset].with_changes(
            **{unit: args.eval_every, "val_robots": args.val_robots, "zero_shot_pools": zero_shot},
            test_policy=args.test_policy,
        )
        request = RunRequest(
            protocol=protocol,
            algorithm=args.algo,
            split=args.split,
            preset=args.preset,
            seed=args.seed,
            out=out,
            task=args.task,
            device=args.device or "auto",
            overrides=tuple(args.set),
            budget=budget,
            test_workers=args.test_workers,
        )
        plan = plan_run(request)
    if (notice := plan.algorithm_class.preset_notice(args.preset)) is not None:
        print(notice)
    try:
        run_training(plan, bar=_show_bar(args))
    except (RunExists, RunBusy, CannotRun) as error:  # the user's to settle; any other error is a bug
        raise UserError(str(error)) from error
    except BaseException as error:
        if not Interrupted.by(error):
            raise
        raise interrupted(plan.request.directory) from None


def _finetune(args: argparse.Namespace) -> None:
    from hcp_bench.cli_records import finetune_run_directory
    from hcp_bench.runner.finetune import FinetuneRequest, prepare_finetune, run_finetune
    from hcp_bench.runner.plan import CannotRun

    unit, budget = ("steps", args.steps) if args.steps is not None else ("episodes", args.episodes)
    request = FinetuneRequest(
        run=finetune_run_directory(args),
        pool=args.pool,
        unit=unit,
        budget=budget,
        every=args.eval_every,
        robots=args.robots,
        scratch=not args.no_scratch,
        device=args.device,
    )
    with reading_user_input():  # a missing run or checkpoint, a pool the split lacks, a changed schedule
        try:
            plan = prepare_finetune(request)
        except CannotRun as error:
            raise UserError(str(error)) from error
    print(run_finetune(plan))  # what fails from here on is not the user's


def _show_bar(args: argparse.Namespace) -> bool:
    """A progress bar on a terminal; plain lines with --quiet or when stdout is not one."""
    return not args.quiet and sys.stdout.isatty()


WORTH_A_WORKER = 100
"""Episodes a test pool needs before a second process pays for its start (loading the policy)."""


def _default_test_workers(args: argparse.Namespace) -> int:
    """`run`'s test workers when not given: two where two cores are free and the final test's
    pools hold `WORTH_A_WORKER` episodes or more (the `cpu` and `paper` presets' 10 x 100)."""
    from hcp_bench.runner.plan import PROTOCOLS
    from hcp_bench.runner.processes import free_cores

    protocol = PROTOCOLS.get(args.preset)
    if args.resume is not None:
        try:
            protocol = json.loads((Path(args.resume) / "run.json").read_text()).get("protocol") or {}
            sizes = int(protocol.get("test_trials", 1)) * int(protocol.get("test_robots", 1))
        except (OSError, ValueError, TypeError):
            return 1  # resume reports what is wrong with the folder
    else:
        sizes = protocol.test_trials * protocol.test_robots if protocol is not None else 1
    return free_cores() if sizes >= WORTH_A_WORKER else 1


def _eval(args: argparse.Namespace) -> None:
    from hcp_bench.algorithms import get_algorithm
    from hcp_bench.robots.splits import load_split
    from hcp_bench.runner import evaluate_pool, load_run, pools_to_test
    from hcp_bench.runner.checkpoints import counts_of
    from hcp_bench.runner.evaluation import check_evaluation, untrained_algorithm
    from hcp_bench.runner.evaluations import EvaluationClock, EvaluationFile, expected_pace, plan_text, run_test_sizes
    from hcp_bench.runner.invocation import recorded_command
    from hcp_bench.runner.plan import HELD_OUT, check_family, split_task
    from hcp_bench.runner.pool_workers import evaluate_in_workers, tested_policy_of
    from hcp_bench.runner.rundir import tested_checkpoint

    if args.record is not None:
        from hcp_bench.cli_records import eval_record

        args.trials = 10 if args.trials is None else args.trials
        return eval_record(args)
    if args.robots_dir is not None:
        raise UserError("--robots-dir tests a published policy: give it with --record R")
    tested, info = {}, None  # the checkpoint tested, and the run's run.json, for a trained run
    with reading_user_input():  # unknown algorithm or split, a missing or broken run directory
        if args.run_dir is not None:
            if args.algo_seed != 0:
                raise ValueError("--algo-seed is for a row built here: a trained run acts as its checkpoint says")
            algorithm, info = load_run(args.run_dir, device=args.device, tested=True)
            build = functools.partial(tested_policy_of, args.run_dir, args.device)
            tested = {"checkpoint": str(tested_checkpoint(args.run_dir, info)), **counts_of(algorithm)}
            if args.algo is not None and args.algo != info["algorithm"]:
                raise ValueError(f"{args.run_dir} holds a run of {info['algorithm']!r}, not {args.algo!r}")
            split = args.split or info["split"]
            task = split_task(split, args.task or info["task"])
            trials, robots = run_test_sizes(info)  # the run's own final test, unless given
        else:
            if args.algo is None or args.split is None:
                raise ValueError("give --run DIR, or --algo and --split for an algorithm that needs no training")
            algorithm_class = get_algorithm(args.algo)
            if algorithm_class.learns:
                raise ValueError(f"{args.algo} learns: give the run directory of a trained one (--run DIR)")
            split, task = args.split, split_task(args.split, args.task)
            check_family(algorithm_class, task)
            build = functools.partial(untrained_algorithm, args.algo, split, task, args.algo_seed)
            algorithm = build()
            trials, robots = 10, 100
        args.trials = trials if args.trials is None else args.trials
        args.robots = robots if args.robots is None else args.robots
        tests = list(pools_to_test(split))
        named = load_split(split).pool_named  # either case: test:e is test:E
        pools = list(dict.fromkeys(tests[0] if pool == HELD_OUT else named(pool) for pool in _pool_list(args.pool)))
        pools = pools or tests  # each once: `test:e,held-out` names test:E twice
        for pool in pools:
            check_evaluation(split, pool, args.trials, args.robots, args.hopper_steps)
    if args.workers is None:  # two where two cores are free and the pools are worth it
        from hcp_bench.runner.processes import free_cores

        args.workers = free_cores() if args.trials * args.robots >= WORTH_A_WORKER else 1
    results = []  # what fails from here on is not the user's
    quiet = args.json or args.quiet
    pace = expected_pace(args.run_dir) if info is not None else None
    if tested and not quiet:
        line = plan_text(tested, split, pools, args.trials, args.robots, pace, args.workers)
        print(line, file=sys.stderr, flush=True)
    evaluation = dict(trials=args.trials, robots=args.robots, seed=args.seed, hopper_steps=args.hopper_steps)
    kept = None  # the run directory's record of this evaluation
    if info is not None:
        arguments = dict(split=split, task=task, pools=pools, **evaluation, device=args.device, workers=args.workers)
        checkpoint = dict(tested, checkpoint=Path(tested["checkpoint"]).name)  # a file of the run directory
        record = dict(command=recorded_command(), algorithm=info["algorithm"], tested=checkpoint, arguments=arguments)
        every = split == info["split"] and sorted(pools) == sorted(tests)
        try:
            kept = EvaluationFile(args.run_dir, record, all_test_pools=every, run_split=info["split"])
        except OSError as error:  # a run directory this user cannot write: the results are printed only
            print(f"hcp-bench: warning: the results will not be kept in {args.run_dir}: {error}", file=sys.stderr)
    try:
        if args.workers > 1 and len(pools) > 1:

            def report(line: str) -> None:
                if not quiet:
                    print(line, file=sys.stderr, flush=True)

            lines = not quiet  # each worker's pool every 100 episodes
            results, policies = evaluate_in_workers(
                build, split, pools, task, args.workers, report, lines, **evaluation
            )
            expected = counts_of(algorithm)
            changed = [pool for pool, counts in zip(pools, policies) if tested and counts != expected]
            if changed:  # the run wrote a new checkpoint while its workers loaded it (it is still training)
                if kept is not None:
                    kept.discard()
                raise UserError(
                    f"{args.run_dir}: its checkpoint was replaced while {', '.join(changed)} were tested "
                    "(is it still training?); test it again"
                )
            if kept is not None:
                for result in results:
                    kept.add(result)
            if not args.json:
                print("\n".join(result.summary() for result in results), flush=True)
        else:
            episodes = args.trials * args.robots
            clock = EvaluationClock(len(pools) * episodes, known=pace is not None)
            for index, pool in enumerate(pools):
                bar = not quiet and sys.stderr.isatty()  # a bar shows the time left; else the clock's lines
                with _episode_progress(pool, episodes, quiet=not bar) as progress:
                    if not bar and not quiet:
                        progress = clock.progress(pool, episodes, pools_after=len(pools) - 1 - index)
                    result = evaluate_pool(algorithm, split, pool, task, progress=progress, **evaluation)
                results.append(result)
                if kept is not None:
                    kept.add(result)
                if not args.json:
                    print(result.summary(), flush=True)
    except BaseException as error:
        if not Interrupted.by(error):
            raise
        if kept is not None and not results:
            kept.discard()  # nothing to keep
        done = f"{len(results)} of {len(pools)} pools"
        where = f"; the results of {done} are kept in {kept.path}" if kept is not None and results else ""
        raise Interrupted(f"interrupted{where}") from None
    if kept is not None:
        path = kept.finish()
        if not args.quiet:
            print(f"kept in {path}", file=sys.stderr, flush=True)
    if args.json:
        tested_json = {"tested": tested} if tested else {}  # which checkpoint of a run, at which counts
        data = {"algorithm": algorithm.name, **tested_json, "results": [r.to_dict() for r in results]}
        print(json.dumps(data, indent=2))


def _leaderboard_build(args: argparse.Namespace) -> None:
    from hcp_bench.files import BrokenFile
    from hcp_bench.leaderboard import build
    from hcp_bench.leaderboard.build import DuplicateSeed

    if not Path(args.runs).is_dir():
        raise UserError(f"no runs directory at {args.runs}")
    said = []

    def report(line: str) -> None:
        said.append(line)
        print(line, flush=True)

    allowed = {"allow_small": args.allow_small, "allow_dirty": args.allow_dirty}
    with reading_user_input((BrokenFile, DuplicateSeed)):  # a broken run file, a seed run twice
        written = build(Path(args.runs), Path(args.out), report, **allowed)
    if not written and said:  # every finished run was left out, each named above
        print(f"nothing written to {args.out}: no finished run under {args.runs} may enter it")
    elif not written:
        print(f"no finished runs (with evaluation.json) under {args.runs}")
    for task, path in sorted(written.items()):
        print(f"{task}: {path}")


def _leaderboard_export(args: argparse.Namespace) -> None:
    from hcp_bench.leaderboard import export

    option, path = ("--csv", args.csv) if args.out is None else ("--out", args.out)
    if args.csv is not None:
        print("hcp-bench: --csv is deprecated: name the file with --out (for either --format)", file=sys.stderr)
    if not Path(path).parent.is_dir():  # as plot's --out: a typo in the folder is not made one
        raise UserError(f"{option} {path}: no directory {Path(path).parent}")
    with reading_user_input():  # an unknown task, a missing or broken leaderboard, --out a folder
        count = export(Path(args.boards), Path(path), args.task, args.format)
    print(f"{count} rows to {path}")


def _plot(args: argparse.Namespace) -> None:
    from hcp_bench import plots
    from hcp_bench.files import BrokenFile
    from hcp_bench.leaderboard.build import DuplicateSeed

    nothing_to_plot = (plots.NoRuns, BrokenFile, DuplicateSeed)

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise UserError(f"--out {out}: plots are PNG files; name one ending in .png")
    if not out.parent.is_dir():
        raise UserError(f"--out {out}: no directory {out.parent}")
    if args.kind == "finetune":
        from hcp_bench.runner.finetune import finetune_directory
        from hcp_bench.runner.plan import test_pools_named
        from hcp_bench.runner.rundir import info_of

        if args.run_dir is None or args.pool is None:
            raise UserError("plot finetune needs --run DIR (a run directory) and --pool (the pool fine-tuned on)")
        with reading_user_input():  # not a run directory, or a pool its split does not test
            (pool,) = test_pools_named(info_of(Path(args.run_dir))["split"], [args.pool])
        with reading_user_input(nothing_to_plot):  # not a fine-tuning directory
            print(plots.finetune_curves(finetune_directory(args.run_dir, pool), out))
        return
    if not Path(args.runs).is_dir():
        raise UserError(f"no runs directory at {args.runs}")
    if args.kind != "damping" and args.split is None:
        raise UserError(f"plot {args.kind} needs --split")
    if args.split is not None:
        from hcp_bench.robots.splits import load_split

        with reading_user_input():  # an unknown split or pool, with the closest names
            split = load_split(args.split)
            if args.kind == "curves" and args.pool is not None:  # val, or a test pool, in either case
                among = ("val", *split.test)
                args.pool = split.pool_named(args.pool, among=among, kind="validation or test pool")
    with reading_user_input(nothing_to_plot):  # no matching runs, a broken file among them
        if args.kind == "curves":
            path = plots.learning_curves(Path(args.runs), args.split, out, pool=args.pool or "val")
        elif args.kind == "zero-shot":
            path = plots.zero_shot(Path(args.runs), args.split, out)
        else:
            path = plots.damping_violins(Path(args.runs), out)
    print(path)


def _sweep(args: argparse.Namespace) -> None:
    from hcp_bench.algorithms import Budget
    from hcp_bench.files import BrokenFile
    from hcp_bench.leaderboard.build import DuplicateSeed
    from hcp_bench.runner.sweep import check_sweep_options, parse_seeds, sweep, sweep_requests

    with reading_user_input():  # unknown names, a bad seed range, budget or folder, Ray missing or unreachable
        budget = Budget(episodes=args.episodes) if args.episodes is not None else None
        budget = Budget(steps=args.steps) if args.steps is not None else budget
        requests = sweep_requests(
            [name.strip() for name in args.algos.split(",")],
            [_split_name(name.strip()) for name in args.splits.split(",")],
            parse_seeds(args.seeds),
            preset=args.preset,
            budget=budget,
            out=Path(args.out),
            task=args.task,
            zero_shot=_pool_list(args.zero_shot),
            test_policy=args.test_policy,
            overrides=args.set,
            test_workers=args.test_workers,
        )
        check_sweep_options(
            args.backend, args.workers, args.retries, address=args.address, out=Path(args.out), boards=Path(args.boards)
        )
    print(f"{len(requests)} runs on {args.backend} with {args.workers} workers")
    with reading_user_input((BrokenFile, DuplicateSeed)):  # a broken run file or a seed twice under --out
        outcomes = sweep(  # a failed run is an outcome
            requests,
            backend=args.backend,
            workers=args.workers,
            address=args.address,
            retries=args.retries,
            boards=Path(args.boards),
        )
    failed = [outcome for outcome in outcomes if outcome["status"] == "failed"]
    if failed:
        summary = f"{len(failed)} of {len(outcomes)} runs failed: " + "; ".join(
            f"{outcome['directory']}: {outcome['error']}" for outcome in failed
        )
        if all(outcome.get("retry") is False for outcome in failed):  # each refused the task asked of it
            raise UserError(summary)
        raise RunsFailed(f"{summary} (each run's sweep.log holds its traceback)")


def _splits_list(args: argparse.Namespace) -> None:
    from hcp_bench.robots.splits import list_splits, load_split

    for name in list_splits():
        print(f"{name:16s} {load_split(name).description}")


def _splits_show(args: argparse.Namespace) -> None:
    from hcp_bench.robots.splits import load_split, split_sha256

    with reading_user_input():
        split = load_split(args.name)
    data = split.to_dict()
    data["sha256"] = split_sha256(args.name)
    data["pool_sizes"] = {pool: len(split.robots(pool)) for pool in split.pools}
    print(json.dumps(data, indent=2))


def _bank_generate(args: argparse.Namespace) -> None:
    from hcp_bench.robots.bank import BANK_PATH, write_bank
    from hcp_bench.robots.splits import write_splits

    path = Path(args.out) if args.out else BANK_PATH
    if path.exists() and not args.force:
        raise UserError(f"{path} exists; the bank is frozen (pass --force to regenerate it)")
    digest = write_bank(path)
    print(f"{path}: sha256 {digest}")
    if not args.out:
        for split_path in write_splits(digest):
            print(split_path)


def _bank_verify(args: argparse.Namespace) -> None:
    from hcp_bench.robots.bank import load_bank
    from hcp_bench.robots.splits import list_splits, load_split

    with reading_user_input():  # a bank file that was modified
        bank = load_bank()
    for name in list_splits():
        for pool in load_split(name).pools:
            load_split(name).robots(pool, bank)
    count = sum(len(group) for group in bank.groups.values())
    print(
        f"{bank.path}: sha256 {bank.sha256} OK, {count} robots in {len(bank.groups)} groups, "
        f"{len(list_splits())} splits resolve"
    )


DESCRIPTION = """Does a policy trained on some robots work on robots it has never seen? hcp-bench trains
and tests cross-robot transfer on frozen, hashed held-out robot splits (after Hardware
Conditioned Policies, Chen, Murali and Gupta, NeurIPS 2018), and builds leaderboards anyone
can reproduce."""


class _ShowDefaults(argparse.RawDescriptionHelpFormatter):
    """Help text with each option's default."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        shown = not any(default is hidden for hidden in (None, False, argparse.SUPPRESS)) and default != []
        if action.option_strings and shown and "default" not in text:  # not when the help says it
            text += " (default: %(default)s)"
        return text


def _type_name(name: str) -> str:
    """A robot type in either case (`e`, `E`, `Fetch_Like`)."""
    by_lower = {kind.lower(): kind for kind in ROBOT_TYPES}
    return by_lower.get(name.lower(), name)


def _split_name(name: str) -> str:
    """A split in either case (`reacher-e`, `Hopper`): the name its manifest has."""
    from hcp_bench.robots.splits import split_named

    return split_named(name)


class _Parser(argparse.ArgumentParser):
    """argparse's parser, its errors in one line (the usage is one `--help` away)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _seed(text: str) -> int:
    """A seed: an integer of 0 or more (numpy and Gymnasium take no others)."""
    if not text.strip().isdigit():
        raise argparse.ArgumentTypeError(f"expected a seed of 0 or more, got {text!r}")
    return int(text)


def _workers(text: str) -> int:
    """A number of processes: 1 or more."""
    if not text.strip().isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected 1 or more processes, got {text!r}")
    return int(text)


def _formatted(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Gives `parser` and every sub-command's parser the help formatter that shows defaults."""
    parser.formatter_class = _ShowDefaults
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _formatted(sub)
    return parser


def build_parser() -> argparse.ArgumentParser:
    from hcp_bench import __version__

    parser = _Parser(prog="hcp-bench", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"hcp-bench {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    robots = commands.add_parser("robots", help="sample, encode and picture robots").add_subparsers(
        dest="action", required=True
    )
    sample = robots.add_parser(
        "sample", help="write ROBOT_ID.urdf (or ROBOT_ID.xml, MJCF) and ROBOT_ID.json per sampled robot"
    )
    sample.add_argument("--type", required=True, type=_type_name, choices=list(ROBOT_TYPES), help="robot type")
    sample.add_argument("--count", type=int, default=1, help="robots to sample")
    sample.add_argument("--seed", type=_seed, default=0, help="sampling seed (same seed, same robots)")
    sample.add_argument("--tool", choices=TOOLS, default="gripper", help="the tool at the wrist")
    sample.add_argument(
        "--format",
        choices=list(EXPORT_FORMATS),
        default="urdf",
        help="urdf: portable URDF (no armature rotors, damping and friction in <dynamics>); mjcf: MuJoCo XML",
    )
    sample.add_argument("--out", required=True, help="output folder")
    sample.set_defaults(run=_robots_sample)

    encode = robots.add_parser("encode", help="print a hardware encoding as JSON")
    encode.add_argument("file", help="a robot spec (.json) or a URDF file")
    kinds = ("kinematic", "kinematic_world", "dynamics", "lengths", "random")  # ENCODING_KINDS, not importing Pinocchio
    encode.add_argument("--kind", choices=kinds, default="kinematic", help="which encoding")
    encode.add_argument("--ee-link", default="poi", help="end link of a URDF's chain")
    encode.add_argument("--tool", choices=TOOLS, default="gripper", help="the tool at the wrist (spec files)")
    encode.set_defaults(run=_robots_encode)

    show = robots.add_parser("show", help="render a robot of the bank to a PNG, its joints marked")
    show.add_argument("--type", type=_type_name, choices=list(ROBOT_TYPES), default="I", help="robot type")
    show.add_argument("--index", type=int, default=0, help="robot index in the bank group")
    show.add_argument("--pool", choices=("train", "val", "test"), default="train", help="bank group of the type")
    show.add_argument("--tool", choices=TOOLS, default="gripper", help="the tool at the wrist")
    show.add_argument("--grid", action="store_true", help="robot --index of every type (train) in one picture")
    show.add_argument("--out", default="robot.png", help="the image to write (.png, .jpg, .bmp, .tif or .webp)")
    show.set_defaults(run=_robots_show)

    splits = commands.add_parser("splits", help="the frozen held-out robot splits").add_subparsers(
        dest="action", required=True
    )
    splits.add_parser("list", help="names and descriptions").set_defaults(run=_splits_list)
    show_split = splits.add_parser("show", help="a split's manifest, hash and pool sizes")
    show_split.add_argument("name", type=_split_name, help="a split (hcp-bench splits list)")
    show_split.set_defaults(run=_splits_show)

    bank = commands.add_parser("bank", help="the frozen robot bank").add_subparsers(dest="action", required=True)
    generate = bank.add_parser("generate", help="(re)generate the bank and the split manifests")
    generate.add_argument(
        "--out", help="write the bank elsewhere, leaving the splits alone (default: the packaged bank and splits)"
    )
    generate.add_argument("--force", action="store_true", help="overwrite an existing bank")
    generate.set_defaults(run=_bank_generate)
    bank.add_parser("verify", help="check the bank's hash and that every split resolves").set_defaults(run=_bank_verify)

    run = commands.add_parser("run", help="train a registered algorithm on a split's training pool and save it")
    run.add_argument("--algo", help="a registered algorithm (hcp-bench algos list)")
    run.add_argument("--split", type=_split_name, help="a split (hcp-bench splits list)")
    run.add_argument("--resume", metavar="DIR", help="continue an interrupted run from its last checkpoint")
    run.add_argument(
        "--task", help="the split's task, for splits with several: dynamics-only, novel (default: its only task)"
    )
    run.add_argument(
        "--preset",
        choices=("smoke", "cpu", "paper"),
        default="smoke",
        help="the configuration, budget and test sizes: smoke, a minute (10 episodes, a test of 2 robots); cpu, "
        "hours on one core (4,000 episodes on a manipulator, 1 M steps on the hopper; the paper's 10 x 100 "
        "test); paper, the paper's hyper-parameters and test, with no budget of its own (give --episodes or --steps)",
    )
    budget = run.add_mutually_exclusive_group()
    budget.add_argument("--episodes", type=int, help="training episodes (default: the preset's budget)")
    budget.add_argument("--steps", type=int, help="training env steps (default: the preset's budget)")
    run.add_argument("--seed", type=_seed, default=0, help="the run's seed")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="change a field of the preset's config (repeatable), e.g. --set overlap=true",
    )
    run.add_argument("--eval-every", type=int, help="validate every N episodes (or steps); default: the preset's")
    run.add_argument("--val-robots", type=int, help="robots of the val pool per validation; default: the preset's")
    run.add_argument(
        "--zero-shot",
        metavar="POOLS",
        help="test pools (comma-separated, e.g. test:E; held-out: the split's own) also scored at every "
        "validation, for zero-shot curves (default: none)",
    )
    run.add_argument("--test-policy", choices=TEST_POLICY_CHOICES, help=TEST_POLICY_HELP)
    run.add_argument(
        "--device", help="auto (CUDA where present), cpu or cuda; default: auto, and with --resume the run's own"
    )
    run.add_argument(
        "--test-workers",
        type=_workers,
        metavar="N",
        help="processes testing the final test's pools side by side, each loading the tested checkpoint "
        "(the same results; also with --resume) (default: 2 where two cores are free and the test's pools hold "
        "100 episodes or more, else 1)",
    )
    run.add_argument("--quiet", action="store_true", help="plain lines instead of a progress bar")
    run.add_argument("--out", default="runs", help="folder of run directories (ALGO-SPLIT-seedN)")
    run.set_defaults(run=_run, unset={name: run.get_default(name) for name in RUN_SETTINGS})

    tune = commands.add_parser(
        "finetune", help="train a run's policy further on new robots, beside a from-scratch run of the same budget"
    )
    tune.add_argument("--run", dest="run_dir", help="a run directory written by `hcp-bench run`")
    tune.add_argument("--record", help="a published record (leaderboards/records/TASK/NAME), instead of --run")
    tune.add_argument(
        "--out", default="runs/records", help="with --record: the folder the record is made a run directory in"
    )
    tune.add_argument("--pool", required=True, help="the test pool to fine-tune on (e.g. test:E)")
    tune_budget = tune.add_mutually_exclusive_group(required=True)
    tune_budget.add_argument("--episodes", type=int, help="fine-tuning episodes per arm")
    tune_budget.add_argument("--steps", type=int, help="fine-tuning env steps per arm")
    tune.add_argument("--eval-every", type=int, help="score every N episodes (or steps); default: budget / 10")
    tune.add_argument("--robots", type=int, help="robots of the pool per score; default: the run's validation size")
    tune.add_argument("--no-scratch", action="store_true", help="skip the from-scratch arm")
    tune.add_argument("--device", default="auto", help="auto (CUDA where present), cpu or cuda")
    tune.set_defaults(run=_finetune)

    evaluate = commands.add_parser(
        "eval", help="test a trained run, or a row that needs no training, with the paper's protocol"
    )
    evaluate.add_argument("--algo", help="the algorithm (oracle, zero-action, random need no --run)")
    evaluate.add_argument("--run", dest="run_dir", help="a run directory written by `hcp-bench run`")
    evaluate.add_argument(
        "--record", help="a published record (leaderboards/records/TASK/NAME): its policy, no training"
    )
    evaluate.add_argument(
        "--robots-dir", help="with --record: test on these robots (a folder of spec JSONs, as `robots sample` writes)"
    )
    evaluate.add_argument("--split", type=_split_name, help="the split whose pools to test (default: the run's split)")
    evaluate.add_argument(
        "--task", help="the split's task, for splits with several (default: the run's task, or the split's only one)"
    )
    evaluate.add_argument(
        "--pool", help="pools, comma-separated; held-out: the split's first test pool (default: every test pool)"
    )
    evaluate.add_argument("--trials", type=int, help="trials per pool (default: 10; with --run, the run's own test's)")
    evaluate.add_argument(
        "--robots",
        type=int,
        help="robots per trial (default: 100; with --run, the run's own test's; with --robots-dir, its robots, "
        "at most 100)",
    )
    evaluate.add_argument("--seed", type=_seed, default=0, help="first reset seed")
    evaluate.add_argument(
        "--algo-seed",
        type=_seed,
        default=0,
        help="seed of a row built here (random's actions; `run --algo random --seed N` is --algo-seed N)",
    )
    evaluate.add_argument("--hopper-steps", type=int, default=2048, help="steps of a hopper episode")
    evaluate.add_argument(
        "--workers",
        type=_workers,
        metavar="N",
        help="processes testing the pools side by side (the same results) (default: 2 where two cores are free "
        "and a pool holds 100 episodes or more, else 1)",
    )
    evaluate.add_argument("--device", default="auto", help="auto (CUDA where present), cpu or cuda")
    evaluate.add_argument("--json", action="store_true", help="print every result, trial and robot as JSON")
    evaluate.add_argument(
        "--quiet", action="store_true", help="no progress (a bar on a terminal, else a line every 100 episodes)"
    )
    evaluate.set_defaults(run=_eval)

    board = commands.add_parser("leaderboard", help="leaderboards from finished runs").add_subparsers(
        dest="action", required=True
    )
    board_build = board.add_parser("build", help="collect finished runs into leaderboards/<task>.csv")
    board_build.add_argument("--runs", default="runs", help="folder of run directories")
    board_build.add_argument("--out", default="leaderboards", help="folder of the boards")
    board_build.add_argument(
        "--allow-small", action="store_true", help="let tests below the paper's 10 x 100 into the repository's boards"
    )
    board_build.add_argument(
        "--allow-dirty", action="store_true", help="let runs with uncommitted changes into the repository's boards"
    )
    board_build.set_defaults(run=_leaderboard_build)
    from hcp_bench.cli_records import add_parsers

    add_parsers(commands, board)
    board_export = board.add_parser("export", help="write the boards out as one CSV or a Markdown table")
    written = board_export.add_mutually_exclusive_group(required=True)
    written.add_argument("--out", help="the file to write (CSV or Markdown, by --format)")
    written.add_argument("--csv", help="deprecated: the file to write, as --out")
    board_export.add_argument("--task", help="one task's board (default: every board)")
    board_export.add_argument("--format", choices=("csv", "md"), default="csv", help="CSV, or a Markdown table")
    board_export.add_argument("--boards", default="leaderboards", help="folder of the boards")
    board_export.set_defaults(run=_leaderboard_export)

    sweep = commands.add_parser("sweep", help="every algorithm x split x seed as resumable runs, locally or on Ray")
    sweep.add_argument("--algos", required=True, help="algorithms, comma-separated")
    sweep.add_argument("--splits", required=True, help="splits, comma-separated")
    sweep.add_argument("--seeds", default="0", help="seeds: a range 0-4 or a list 0,2,5")
    sweep.add_argument("--task", help="the task, for splits with several (default: each split's only task)")
    sweep.add_argument("--preset", choices=("smoke", "cpu", "paper"), default="smoke", help="every run's preset")
    sweep_budget = sweep.add_mutually_exclusive_group()
    sweep_budget.add_argument("--episodes", type=int, help="training episodes per run (default: the preset's budget)")
    sweep_budget.add_argument("--steps", type=int, help="training env steps per run (default: the preset's budget)")
    sweep.add_argument(
        "--zero-shot", metavar="POOLS", help="as run's; held-out: each split's held-out pool (default: none)"
    )
    sweep.add_argument("--test-policy", choices=TEST_POLICY_CHOICES, help=TEST_POLICY_HELP)
    sweep.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="as run's, for every run")
    sweep.add_argument("--backend", choices=("local", "ray"), default="local", help="a process pool here, or Ray")
    sweep.add_argument("--address", help="a Ray cluster's address (default: start a local Ray instance)")
    sweep.add_argument("--workers", type=int, default=2, help="runs at once (local processes, or local Ray CPUs)")
    sweep.add_argument(
        "--test-workers",
        type=_workers,
        default=1,
        metavar="N",
        help="processes testing each run's final test pools side by side, as run's (with --workers W, "
        "up to W x N processes at once)",
    )
    sweep.add_argument("--retries", type=int, default=1, help="tries again from the checkpoint after a failure")
    sweep.add_argument("--out", default="runs", help="folder of run directories")
    sweep.add_argument("--boards", default="leaderboards", help="folder of the leaderboards built at the end")
    sweep.set_defaults(run=_sweep)

    plot = commands.add_parser("plot", help="PNG figures from finished runs")
    plot.add_argument(
        "kind",
        choices=("curves", "zero-shot", "damping", "finetune"),
        help="learning curves, zero-shot success per test pool, the damping-stress violins, or a fine-tuning run",
    )
    plot.add_argument("--run", dest="run_dir", help="finetune: the run directory that was fine-tuned")
    plot.add_argument(
        "--split", type=_split_name, help="the split whose runs to draw (curves, zero-shot; damping: damping-stress)"
    )
    plot.add_argument(
        "--pool",
        help="curves: val (the default), or a test pool the runs scored (run --zero-shot); "
        "finetune (required): the pool fine-tuned on, or held-out",
    )
    plot.add_argument("--runs", default="runs", help="folder of run directories")
    plot.add_argument("--out", required=True, help="the PNG to write")
    plot.set_defaults(run=_plot)

    algos = commands.add_parser("algos", help="the registered algorithms (entry points)").add_subparsers(
        dest="action", required=True
    )
    algos.add_parser(
        "list", help="name, distribution, version, tasks and what each conditions on (broken plug-ins too)"
    ).set_defaults(run=_algos_list)
    show = algos.add_parser(
        "show", help="one algorithm: what it conditions on, its tasks, its config fields and presets (--set)"
    )
    show.add_argument("name", help="a registered algorithm (hcp-bench algos list)")
    show.set_defaults(run=_algos_show)
    return _formatted(parser)


class RunsFailed(Exception):
    """Runs of a sweep that failed after their retries, not for the user's input: reported in
    one line (their tracebacks are in their logs), exit status 1."""


class Interrupted(Exception):
    """Ctrl-C during `run` or `eval`: reported in one line that says how to go on (`run`) or
    what was kept (`eval`), exit status 130 (as a shell reports SIGINT)."""

    @staticmethod
    def by(error: BaseException) -> bool:
        """Whether `error` is Ctrl-C's KeyboardInterrupt, or an error raised while one was being
        handled: a library that mishandles it (xacro, interrupted in its first import of yaml,
        raises an UnboundLocalError) must not turn Ctrl-C into a traceback."""
        seen = set()
        while error is not None and id(error) not in seen:
            if isinstance(error, KeyboardInterrupt):
                return True
            seen.add(id(error))
            error = error.__context__
        return False


def main(argv: list[str] | None = None) -> int:
    arguments = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(arguments)
    try:
        with recording(command_line(arguments)):  # what runs record as the line that made them
            args.run(args)
        sys.stdout.flush()  # here, not at exit: a pipe's reader may be gone (stdout to a pipe is buffered)
    except UserError as error:
        print(f"hcp-bench: error: {error}", file=sys.stderr)
        return 2
    except RunsFailed as error:
        print(f"hcp-bench: error: {error}", file=sys.stderr)
        return 1
    except Interrupted as error:
        after_a_bar = "\n" if sys.stderr.isatty() else ""  # a progress bar's line, or the terminal's ^C
        print(f"{after_a_bar}hcp-bench: {error}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        if not _reader_gone():  # another pipe (a worker's, a socket): a bug, with its traceback
            raise
        # the reader of stdout stopped reading (`| head`): nothing more is wanted, nor an error
        # when the interpreter flushes stdout at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except PATH_ERRORS as error:
        if error.filename is None:  # not about a path: a bug, with its traceback
            raise
        print(f"hcp-bench: error: {error.filename}: {error.strerror}", file=sys.stderr)
        return 2
    return 0


def _reader_gone() -> bool:
    """Whether stdout is a pipe whose reader has closed it."""
    import select

    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLERR)
        return bool(poller.poll(0))
    except (AttributeError, OSError, ValueError):  # no poll, or stdout is no file
        return False


PATH_ERRORS = (IsADirectoryError, NotADirectoryError, FileExistsError, PermissionError)
"""What the system says of a path the user named (an --out that is a file, a folder given for a
file, no write permission): one line, as for any other bad input."""


if __name__ == "__main__":
    sys.exit(main())
