"""`hcp-bench plot`: PNGs from run directories (learning curves, zero-shot bars, damping violins)."""

import json

import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from PIL import Image

from hcp_bench import plots
from hcp_bench.cli import main
from tests.leaderboard.test_build import _fake_run


def _with_progress(directory, rows):
    lines = ["episodes,steps,wall_seconds,val_score,val_metric"]
    lines += [f"{e},{200 * e},{e},{s},success" for e, s in rows]
    (directory / "progress.csv").write_text("\n".join(lines) + "\n")


def _drawn(path):
    image = np.asarray(Image.open(path).convert("L"), dtype=float)
    return image.shape[0] > 100 and image.std() > 5  # a figure, not a blank page


def _keep_axes(monkeypatch):
    """Each figure's axes as `plots` saves it, by the PNG's name (without `.png`)."""
    drawn, save = {}, plots._save

    def keep_axes(figure, path):
        drawn[path.stem] = figure.axes
        return save(figure, path)

    monkeypatch.setattr(plots, "_save", keep_axes)
    return drawn


def test_curves_and_zero_shot_are_drawn_from_runs(tmp_path, capsys, monkeypatch):
    """Curves: each algorithm's mean over seeds, with the band from the lowest to the highest
    seed; zero-shot: per pool a bar of the trials' mean with their std, pooled over seeds."""
    hcp_e_curves = {0: [0.1, 0.4, 0.6], 1: [0.2, 0.2, 0.6], 2: [0.6, 0.3, 0.6]}  # at 500, 1000, 1500 episodes
    for seed, scores in hcp_e_curves.items():
        _with_progress(_fake_run(tmp_path, f"hcp-e-{seed}", seed, [0.5, 0.7]), zip((500, 1000, 1500), scores))
    for seed in (0, 1):
        ddpg = _fake_run(tmp_path, f"ddpg-{seed}", seed, [0.1, 0.2 + seed / 10], algorithm="ddpg-her")
        _with_progress(ddpg, [(500, 0.0)])
    drawn = _keep_axes(monkeypatch)
    for kind in ("curves", "zero-shot"):
        out = tmp_path / f"{kind}.png"
        assert main(["plot", kind, "--split", "reacher-E", "--runs", str(tmp_path), "--out", str(out)]) == 0
        assert _drawn(out)
    ((curves,), (bars,)) = drawn["curves"], drawn["zero-shot"]
    ddpg, hcp_e = curves.get_lines()
    assert (ddpg.get_label(), hcp_e.get_label()) == ("ddpg-her (2 seeds)", "hcp-e (3 seeds)")
    np.testing.assert_allclose(hcp_e.get_xdata(), [500, 1000, 1500])
    np.testing.assert_allclose(hcp_e.get_ydata(), [30.0, 30.0, 60.0])  # percent, the seeds' mean
    (_, band) = curves.collections  # ddpg-her's, then hcp-e's
    outline = band.get_paths()[0].vertices
    for x, low, high in ((500, 10.0, 60.0), (1000, 20.0, 40.0), (1500, 60.0, 60.0)):  # the lowest and highest seed
        at_x = outline[np.isclose(outline[:, 0], x), 1]
        assert (at_x.min(), at_x.max()) == pytest.approx((low, high)), x
    ddpg_bars, hcp_e_bars = bars.containers[1::2]  # each algorithm's error bar, then its bars
    assert [bar.get_height() for bar in ddpg_bars] == pytest.approx([np.mean([10, 20, 10, 30])])
    assert [bar.get_height() for bar in hcp_e_bars] == pytest.approx([60.0])
    (error_lines,) = bars.containers[0].lines[2]
    bottom, top = error_lines.get_segments()[0][:, 1]
    assert top - bottom == pytest.approx(2 * np.std([10, 20, 10, 30]))  # +- the std over the four trials
    assert curves.get_ylim() == bars.get_ylim() == (0.0, 100.0)  # success: the fixed 0-100 % axis, not the data's


def _hopper_run(root, name, seed, scores, validations):
    """A finished hopper run: trial returns on test:hopper and validation returns at 500, 1000."""
    directory = _fake_run(root, name, seed, scores, pool="test:hopper")
    info = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**info, "split": "hopper", "task": "hopper"}))
    evaluation = json.loads((directory / "evaluation.json").read_text())
    evaluation["results"][0]["metric"] = "return"
    (directory / "evaluation.json").write_text(json.dumps(evaluation))
    rows = [f"{e},{1000 * e},1,{v},return" for e, v in zip((500, 1000), validations)]
    (directory / "progress.csv").write_text(
        "episodes,steps,wall_seconds,val_score,val_metric\n" + "\n".join(rows) + "\n"
    )


def test_the_hoppers_return_keeps_an_automatic_axis(tmp_path, monkeypatch):
    """Only a success rate is held to 0-100 %: returns in the thousands are drawn whole."""
    _hopper_run(tmp_path, "hcp-e-0", 0, [1800.0, 2400.0], [300.0, 2100.0])
    _hopper_run(tmp_path, "hcp-e-1", 1, [1500.0, 2000.0], [250.0, 1900.0])
    drawn = _keep_axes(monkeypatch)
    for kind in ("curves", "zero-shot"):
        out = tmp_path / f"{kind}.png"
        assert main(["plot", kind, "--split", "hopper", "--runs", str(tmp_path), "--out", str(out)]) == 0
        assert _drawn(out)
    ((curves,), (bars,)) = drawn["curves"], drawn["zero-shot"]
    assert curves.get_ylabel() == "validation return" and bars.get_ylabel() == "return"
    bottom, top = curves.get_ylim()
    assert bottom <= 250.0 and 2100.0 <= top < 3000.0, "the returns' own range, not 0-100"
    assert np.mean([1800, 2400, 1500, 2000]) + np.std([1800, 2400, 1500, 2000]) <= bars.get_ylim()[1] < 3000.0


def test_zero_shot_curves_come_from_the_runs_that_scored_the_pool(tmp_path, capsys):
    directory = _fake_run(tmp_path, "hcp-e-0", 0, [0.5])
    (directory / "progress.csv").write_text(
        "episodes,steps,wall_seconds,val_score,val_metric,test:E_score\n500,1e5,9,0.2,success,0.1\n1000,2e5,18,0.5,success,0.3\n"
    )
    _with_progress(_fake_run(tmp_path, "ddpg-0", 0, [0.1], algorithm="ddpg-her"), [(500, 0.0)])  # no test:E column
    out = tmp_path / "zero-shot-curves.png"
    argv = ["plot", "curves", "--split", "reacher-E", "--runs", str(tmp_path), "--out", str(out)]
    assert main([*argv, "--pool", "test:E"]) == 0 and _drawn(out)
    assert main([*argv, "--pool", "test:e"]) == 0 and main([*argv, "--pool", "VAL"]) == 0  # either case
    assert main([*argv, "--pool", "test:A"]) == 2
    assert "run --zero-shot test:A" in capsys.readouterr().err
    assert main([*argv, "--pool", "train"]) == 2
    assert "no validation or test pool 'train'" in capsys.readouterr().err


def _damping_run(root, name, seed, algorithm, per_pool, episodes=True):
    """A finished damping-stress run: per pool, a list of trials, each (score, distances, lengths)
    of its episodes (`episodes=False`: as recorded before trials kept their episodes)."""
    directory = _fake_run(root, name, seed, [1.0], algorithm=algorithm)
    info = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**info, "split": "damping-stress", "task": "peg-fixed"}))
    results = []
    for pool, trials in per_pool.items():
        recorded = []
        for score, distances, lengths in trials:
            trial = {"robots": ["x"] * len(lengths), "score": score}
            trial.update(distance=float(np.mean(distances)), length=float(np.mean(lengths)))
            if episodes:
                trial.update(distances=distances, lengths=lengths)
            recorded.append(trial)
        results.append({"pool": pool, "metric": "success", "trials": recorded})
    (directory / "evaluation.json").write_text(json.dumps({"results": results}))


def test_damping_violins_show_each_ranges_success_and_its_episodes_distances_and_lengths(tmp_path, monkeypatch):
    """SEED Table 6 and Fig. 11: per damping range the success over trials, and violins of the
    episodes' final distances and lengths, pooled over trials and seeds; a result recorded
    before trials kept their episodes gives its trials' means, and says so."""
    pools = ["test:damping-0.01-2", "test:damping-2-10", "test:damping-40-50"]
    episodes = {  # per pool: two trials of two episodes (success, distance, length)
        pools[0]: [(1.0, [0.01, 0.02], [40, 50]), (0.5, [0.03, 0.2], [60, 200])],
        pools[1]: [(0.5, [0.02, 0.3], [70, 200]), (0.5, [0.01, 0.4], [80, 200])],
        pools[2]: [(0.0, [0.5, 0.6], [200, 200]), (0.0, [0.45, 0.7], [200, 200])],
    }
    _damping_run(tmp_path, "hcp-e-0", 0, "hcp-e", {pool: trials[:1] for pool, trials in episodes.items()})
    _damping_run(tmp_path, "hcp-e-1", 1, "hcp-e", {pool: trials[1:] for pool, trials in episodes.items()})
    _damping_run(tmp_path, "ddpg-0", 0, "ddpg-her", episodes, episodes=False)
    out, drawn = tmp_path / "damping.png", _keep_axes(monkeypatch)
    assert main(["plot", "damping", "--runs", str(tmp_path), "--out", str(out)]) == 0
    assert _drawn(out)
    ((success, distance, length),) = drawn.values()  # one figure
    for axes in (success, distance, length):
        assert [label.get_text() for label in axes.get_xticklabels()] == ["0.01-2", "2-10", "40-50"]
    assert success.get_ylim() == (0.0, 100.0)  # the success rate on the fixed axis; distances and lengths their own
    assert distance.get_ylim()[1] < 1.0 and length.get_ylim()[1] > 100.0
    ddpg, hcp_e = success.containers  # one error bar per algorithm, sorted by name
    # each range's trials over both seeds
    np.testing.assert_allclose(hcp_e.lines[0].get_ydata().astype(float), [75.0, 50.0, 0.0])
    np.testing.assert_allclose(ddpg.lines[0].get_ydata().astype(float), [75.0, 50.0, 0.0])
    for axes, index in ((distance, 1), (length, 2)):
        bodies = [collection for collection in axes.collections if isinstance(collection, PolyCollection)]
        assert [body.get_label() for body in bodies[::3]] == ["ddpg-her (trial means)", "hcp-e"]
        spans = [(path.vertices[:, 1].min(), path.vertices[:, 1].max()) for body in bodies for path in body.get_paths()]
        every_episode = [[value for trial in trials for value in trial[index]] for trials in episodes.values()]
        trial_means = [[np.mean(trial[index]) for trial in trials] for trials in episodes.values()]
        expected = [(min(v), max(v)) for v in trial_means] + [(min(v), max(v)) for v in every_episode]
        np.testing.assert_allclose(spans, expected, err_msg=axes.get_title())


@pytest.mark.parametrize(
    "argv, message",
    [
        (["plot", "curves", "--split", "reacher-E", "--out", "{tmp}/x.jpg"], "ending in .png"),
        (["plot", "curves", "--split", "reacher-E", "--out", "{tmp}/missing/x.png"], "no directory"),
        (["plot", "zero-shot", "--out", "{tmp}/x.png"], "needs --split"),
        (["plot", "curves", "--split", "hopper", "--out", "{tmp}/x.png"], "no run of split 'hopper'"),
    ],
)
def test_plot_reports_bad_input_in_one_line(argv, message, tmp_path, capsys):
    argv = [part.replace("{tmp}", str(tmp_path)) for part in argv] + ["--runs", str(tmp_path)]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_a_broken_run_json_is_named_in_one_line(tmp_path, capsys):
    (tmp_path / "some-run").mkdir()
    (tmp_path / "some-run" / "run.json").write_text("{")
    assert (
        main(["plot", "curves", "--split", "reacher-E", "--runs", str(tmp_path), "--out", str(tmp_path / "x.png")]) == 2
    )
    assert "some-run/run.json is not readable JSON" in capsys.readouterr().err
    (tmp_path / "some-run" / "run.json").write_text('{"algorithm": "hcp-e", "split": "reacher-E"}')
    assert (
        main(["plot", "curves", "--split", "reacher-E", "--runs", str(tmp_path), "--out", str(tmp_path / "x.png")]) == 2
    )
    assert "some-run/run.json lacks ['budget', 'preset', 'seed', 'task']" in capsys.readouterr().err


def test_a_fine_tuning_run_is_drawn_with_both_arms(tmp_path, capsys, monkeypatch):
    directory = tmp_path / "hcp-e-reacher-E-seed0" / "finetune" / "test-E"
    for arm, scores in (("pretrained", (0.3, 0.6, 0.8)), ("scratch", (0.0, 0.1, 0.2))):
        (directory / arm).mkdir(parents=True)
        rows = [f"{e},{200 * e},{e},{s},success" for e, s in zip((0, 50, 100), scores)]
        (directory / arm / "progress.csv").write_text(
            "episodes,steps,wall_seconds,score,metric\n" + "\n".join(rows) + "\n"
        )
    plan = {"algorithm": "hcp-e", "split": "reacher-E", "pool": "test:E", "schedule": {"unit": "episodes"}, "start": {}}
    (directory / "finetune.json").write_text(json.dumps(plan))
    run = {"algorithm": "hcp-e", "split": "reacher-E", "task": "reacher", "preset": "cpu", "seed": 0, "budget": {}}
    (directory.parent.parent / "run.json").write_text(json.dumps(run))
    out, drawn = tmp_path / "finetune.png", _keep_axes(monkeypatch)
    argv = ["plot", "finetune", "--run", str(tmp_path / "hcp-e-reacher-E-seed0"), "--out", str(out)]
    assert main([*argv, "--pool", "test:E"]) == 0 and _drawn(out)
    ((axes,),) = drawn.values()
    assert axes.get_ylim() == (0.0, 100.0)  # success, on the fixed axis
    out.unlink()
    assert main([*argv, "--pool", "held-out"]) == 0 and _drawn(out)  # as `finetune --pool held-out`
    assert main([*argv, "--pool", "test:A"]) == 2
    assert "not a fine-tuning directory" in capsys.readouterr().err
    assert main([*argv, "--pool", "test:Z"]) == 2
    assert "has no test pool 'test:Z'" in capsys.readouterr().err
    assert main(argv) == 2
    assert "needs --run DIR (a run directory) and --pool" in capsys.readouterr().err


def test_one_algorithm_at_two_budgets_draws_two_lines_not_a_seed_claimed_twice(tmp_path, capsys):
    """As the leaderboard keeps them apart: seed 0 of `cpu` at 100 episodes and seed 0 of a
    longer run are two lines (labelled with preset and budget), each with its own seeds."""
    from hcp_bench.plots import _runs

    short = _fake_run(tmp_path, "short", 0, [0.5])
    _with_progress(short, [(50, 0.2), (100, 0.4)])
    longer = _fake_run(tmp_path / "long", "seed0", 0, [0.9])
    info = json.loads((longer / "run.json").read_text())
    (longer / "run.json").write_text(json.dumps({**info, "budget": {"episodes": 300, "steps": None}}))
    _with_progress(longer, [(100, 0.5), (200, 0.7), (300, 0.9)])
    _with_progress(_fake_run(tmp_path, "ddpg", 0, [0.1], algorithm="ddpg-her"), [(100, 0.0)])
    labels = sorted(label for _, _, label in _runs(tmp_path, "reacher-E"))
    assert labels == ["ddpg-her", "hcp-e (cpu, 100 episodes)", "hcp-e (cpu, 300 episodes)"]
    other_task = _fake_run(tmp_path / "peg", "seed0", 0, [0.3], algorithm="ddpg-her")  # a split with two tasks
    info = json.loads((other_task / "run.json").read_text())
    (other_task / "run.json").write_text(json.dumps({**info, "task": "peg-fixed"}))
    assert sorted(label for _, _, label in _runs(tmp_path, "reacher-E"))[:2] == [
        "ddpg-her (peg-fixed)",
        "ddpg-her (reacher)",
    ]
    other_task.joinpath("run.json").unlink()
    out = tmp_path / "curves.png"
    assert main(["plot", "curves", "--split", "reacher-E", "--runs", str(tmp_path), "--out", str(out)]) == 0
    assert _drawn(out)
    other = _fake_run(tmp_path / "again", "seed0", 0, [0.5])  # the same line's seed 0 twice: refused
    _with_progress(other, [(50, 0.2), (100, 0.4)])
    assert main(["plot", "curves", "--split", "reacher-E", "--runs", str(tmp_path), "--out", str(out)]) == 2
    assert "hcp-e (cpu, 100 episodes)" in capsys.readouterr().err


def _progress_rows(directory, rows):
    """`progress.csv` rows as (episodes, steps, score)."""
    lines = ["episodes,steps,wall_seconds,val_score,val_metric"]
    lines += [f"{e},{s},1,{v},success" for e, s, v in rows]
    (directory / "progress.csv").write_text("\n".join(lines) + "\n")


def _budget(directory, **budget):
    info = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**info, "budget": {"episodes": None, "steps": None, **budget}}))


def test_seeds_are_matched_validation_by_validation_not_at_exact_counts(tmp_path):
    """A step budget's counts pass each mark by a few steps, differently per seed: before, only
    the counts every seed shared were drawn (here none but the first)."""
    from hcp_bench.plots import curve_lines

    for seed, offsets in ((0, (0, 20, 35)), (1, (0, 7, 12))):
        directory = _fake_run(tmp_path, f"ddpg-{seed}", seed, [0.5], algorithm="ddpg-her")
        _budget(directory, steps=300)
        _progress_rows(directory, [(k, 100 * k + offset, 0.1 * k + seed / 10) for k, offset in enumerate(offsets)])
    unit, _, curves = curve_lines(tmp_path, "reacher-E")
    (curve,) = curves.values()
    assert unit == "steps" and curve.x.tolist() == [0, 113.5, 223.5]
    assert np.allclose(curve.scores, [[0.0, 0.1, 0.2], [0.1, 0.2, 0.3]])


def test_runs_budgeted_in_episodes_and_in_steps_share_an_axis_of_steps(tmp_path):
    """Before, the axis took the unit of whichever run was read last, and drew the others'
    episode counts on an axis labelled steps."""
    from hcp_bench.plots import curve_lines

    episodes = _fake_run(tmp_path, "hcp-e", 0, [0.5])
    _progress_rows(episodes, [(500, 100_000, 0.2), (1000, 200_000, 0.5)])
    steps = _fake_run(tmp_path, "ddpg", 0, [0.5], algorithm="ddpg-her")
    _budget(steps, steps=50_000)
    _progress_rows(steps, [(130, 25_000, 0.1), (260, 50_000, 0.3)])
    unit, _, curves = curve_lines(tmp_path, "reacher-E")
    assert unit == "steps"
    assert curves["hcp-e"].x.tolist() == [100_000, 200_000] and curves["ddpg-her"].x.tolist() == [25_000, 50_000]
    steps.joinpath("run.json").unlink()
    assert curve_lines(tmp_path, "reacher-E")[0] == "episodes"


def test_seeds_validated_at_other_intervals_are_refused_not_averaged(tmp_path, capsys):
    for seed, every in ((0, 500), (1, 1000)):
        _progress_rows(_fake_run(tmp_path, f"hcp-e-{seed}", seed, [0.5]), [(every, 0, 0.2), (2 * every, 0, 0.4)])
    out = tmp_path / "curves.png"
    assert main(["plot", "curves", "--split", "reacher-E", "--runs", str(tmp_path), "--out", str(out)]) == 2
    assert "the seeds of hcp-e were validated at different episodes counts" in capsys.readouterr().err


def test_a_seed_with_one_validation_at_another_interval_is_refused_too(tmp_path, capsys):
    _progress_rows(_fake_run(tmp_path, "hcp-e-0", 0, [0.5]), [(500, 0, 0.2), (1000, 0, 0.4), (1500, 0, 0.5)])
    _progress_rows(_fake_run(tmp_path, "hcp-e-1", 1, [0.5]), [(1000, 0, 0.4)])  # --eval-every 1000
    out = tmp_path / "curves.png"
    assert main(["plot", "curves", "--split", "reacher-E", "--runs", str(tmp_path), "--out", str(out)]) == 2
    assert "validated at different episodes counts" in capsys.readouterr().err


def test_runs_of_another_version_or_bank_are_other_lines_as_they_are_other_rows(tmp_path):
    from hcp_bench.plots import _runs

    _fake_run(tmp_path, "old", 0, [0.5])
    newer = _fake_run(tmp_path, "new", 0, [0.5])
    info = json.loads((newer / "run.json").read_text())
    (newer / "run.json").write_text(json.dumps({**info, "distribution_version": "0.2.0", "bank_sha256": "c" * 64}))
    labels = sorted(label for _, _, label in _runs(tmp_path, "reacher-E"))
    assert labels == ["hcp-e (version 0.1.0, robots sssssss/bbbbbbb)", "hcp-e (version 0.2.0, robots sssssss/ccccccc)"]


def test_runs_that_test_another_policy_are_other_lines_labelled_with_it(tmp_path):
    from hcp_bench.plots import _runs

    _fake_run(tmp_path, "last", 0, [0.5])
    best = _fake_run(tmp_path, "best", 0, [0.5])
    info = json.loads((best / "run.json").read_text())
    (best / "run.json").write_text(json.dumps({**info, "protocol": {"val_robots": 50, "test_policy": "best-val"}}))
    labels = sorted(label for _, _, label in _runs(tmp_path, "reacher-E"))
    assert labels == ["hcp-e (tests best-val)", "hcp-e (tests last)"]
