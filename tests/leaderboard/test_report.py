"""`hcp-bench leaderboard report`: the results page and the README's table, generated from the
boards, records and plan; the committed ones are what the command writes."""

from pathlib import Path

import pytest

from hcp_bench.campaign.plan import load_plan
from hcp_bench.leaderboard.build import COLUMNS, write_rows
from hcp_bench.leaderboard.report import README_END, README_START, readme_table, render_page, with_readme_table

ROOT = Path(__file__).parents[2]
PLAN = """
version = 1
[[finding]]
id = "zero-shot-reacher"
title = "Zero-shot, reacher"
claim = "HCP-E transfers"
paper = "table"

[[cells]]
finding = "zero-shot-reacher"
split = "reacher-E"
algorithms = ["hcp-e", "ddpg-her", "ddpg-her-tool"]
seeds = [0, 1, 2]
episodes = 4000

[paper.table]
source = "a table"
hcp-e = { "test:A" = [90.0, 2.0], "test:B" = [80.0, 2.0] }
"""


def test_the_committed_results_page_and_readme_table_are_what_the_command_writes():
    plan = load_plan(ROOT / "leaderboards" / "plan.toml")
    boards = ROOT / "leaderboards"
    assert (ROOT / "docs" / "results.md").read_text() == render_page(plan, boards)
    readme = (ROOT / "README.md").read_text()
    assert with_readme_table(readme, readme_table(plan, boards)) == readme


def _row(algorithm, pool, mean, seeds=3, low=None, high=None):
    row = {column: "" for column in COLUMNS}
    row.update(
        task="reacher", split="reacher-E", pool=pool, algorithm=algorithm, preset="cpu", budget_episodes="4000",
        seeds=str(seeds), seed_list=" ".join(map(str, range(seeds))), metric="success", mean=str(mean), std="0.02",
        iqm=str(mean), iqm_low=str(low if low is not None else mean - 0.02), iqm_high=str(high or mean + 0.02),
        trials="10", robots="100", command=f"hcp-bench run --algo {algorithm} --split reacher-E",
        record=" ".join(f"records/reacher/{algorithm}-reacher-E-seed{s}-e4000" for s in range(seeds)),
        record_sha256=" ".join("0" * 64 for _ in range(seeds)), date="2026-12-25T00:00:00+00:00",
    )  # fmt: skip
    return row


@pytest.mark.parametrize(
    "hcp_e, ddpg, verdict",
    [(0.85, 0.02, "reproduced"), (0.55, 0.02, "partly"), (0.15, 0.05, "not reproduced")],
)
def test_the_verdict_follows_the_stated_rule(tmp_path, hcp_e, ddpg, verdict):
    (tmp_path / "plan.toml").write_text(PLAN)
    plan = load_plan(tmp_path / "plan.toml")
    pools = ["test:E", "test:A", "test:B", "test:C", "test:D", "test:F", "test:G", "test:H", "test:I"]
    rows = [_row(a, pool, mean) for pool in pools for a, mean in (("hcp-e", hcp_e), ("ddpg-her", ddpg))]
    rows += [_row("ddpg-her-tool", pool, 0.5, low=0.4, high=0.6) for pool in pools]
    rows += [{**_row("oracle", pool, 0.97, seeds=1), "record": "", "record_sha256": ""} for pool in pools]
    write_rows(tmp_path / "reacher.csv", rows)
    page = render_page(plan, tmp_path)
    assert f"| Zero-shot, reacher | reacher-E | {verdict} |" in page
    assert "| test:A | 90.0 +- 2.0 |" in page and "97.0" in page  # the paper's figure, the oracle's ceiling
    answer = {"reproduced": "yes: the intervals do not overlap", "partly": "not told apart: the intervals overlap"}
    answer = answer.get(verdict, "no: DDPG+HER given the tool pose is better")  # its [0.4, 0.6] against ours
    assert "Does HCP-E beat DDPG+HER given its tool pose? On test:E" in page and answer in page


def test_rows_without_records_or_of_another_budget_are_not_the_plans(tmp_path):
    (tmp_path / "plan.toml").write_text(PLAN)
    plan = load_plan(tmp_path / "plan.toml")
    rows = [{**_row("hcp-e", "test:E", 0.9), "record": ""}]  # a row of no record
    rows += [{**_row("ddpg-her", "test:E", 0.0), "budget_episodes": "10000"}]  # nor of the plan's budget
    write_rows(tmp_path / "reacher.csv", rows)
    assert "| Zero-shot, reacher | reacher-E | not yet run |" in render_page(plan, tmp_path)


def test_the_readme_table_replaces_only_its_section():
    readme = f"# Title\n\n## Results\n{README_START}\nold\n{README_END}\n\n## Next\n"
    assert with_readme_table(readme, "new") == f"# Title\n\n## Results\n{README_START}\nnew\n{README_END}\n\n## Next\n"
    with pytest.raises(ValueError, match="no <!-- results:start -->"):
        with_readme_table("# no markers", "new")


def test_a_section_with_records_draws_its_curves_and_bars(tmp_path):
    from hcp_bench.algorithms import Budget
    from hcp_bench.leaderboard.build import build
    from hcp_bench.leaderboard.report import write_report
    from hcp_bench.runner import RunRequest, run_training
    from hcp_bench.runner.plan import PROTOCOLS
    from hcp_bench.runner.records import publish_record

    protocol = PROTOCOLS["smoke"].with_changes(zero_shot_pools=("test:E",))
    request = RunRequest(
        algorithm="hcp-e", split="reacher-E", budget=Budget(episodes=5), out=tmp_path / "runs", protocol=protocol
    )
    boards = tmp_path / "boards"
    publish_record(run_training(request, report=lambda line: None), boards)
    build(boards / "records", boards, report=lambda line: None)
    (tmp_path / "plan.toml").write_text(
        PLAN.replace("episodes = 4000", 'episodes = 5\npreset = "smoke"\nzero_shot = ["test:E"]')
    )
    page = tmp_path / "docs" / "results.md"
    page.parent.mkdir()
    written = write_report(load_plan(tmp_path / "plan.toml"), boards, page, None)
    names = sorted(path.name for path in written[1:])
    assert names == ["reacher-E-pools.png", "reacher-E-validation.png", "reacher-E-zero-shot.png"]
    assert all(path.stat().st_size > 0 for path in written)
    text = page.read_text()
    assert "(results/reacher-E-zero-shot.png)" in text and "records/reacher/hcp-e-reacher-E-seed0-e5" in text


def test_an_evaluation_finding_reads_its_cells_result_files(tmp_path):
    import json

    (tmp_path / "plan.toml").write_text(
        PLAN
        + """
[[finding]]
id = "new-robots"
title = "New robots"
claim = "it drives them"
paper = "fig"

[[cells]]
finding = "new-robots"
kind = "eval"
record_of = { finding = "zero-shot-reacher", algorithm = "hcp-e" }
split = "novel"
task = "peg-fixed"
algorithms = ["hcp-e"]
seeds = [0, 1]
test = ["test:J"]

[paper.fig]
source = "a figure"
hcp-e = { "test:J" = [86.3, 4.4] }
"""
    )
    plan = load_plan(tmp_path / "plan.toml")
    results = tmp_path / "results"
    results.mkdir()
    page = render_page(plan, tmp_path)
    assert "| New robots | - | not yet run | 2 of its 2 cells have no result yet |" in page
    for seed, score in ((0, 0.8), (1, 0.9)):
        trials = [{"score": score, "robots": ["J-test-0000"]}] * 10
        data = {"task": "peg-fixed", "results": [{"pool": "test:J", "trials": trials}]}
        (results / f"eval-hcp-e-novel-peg-fixed-seed{seed}.json").write_text(json.dumps(data))
    page = render_page(plan, tmp_path)
    assert "| New robots | novel | reproduced |" in page
    assert "| test:J | 86.3 +- 4.4 | 85.0 +- 5.0 (1 seed: no interval) |" not in page  # two seeds' records
    assert "| test:J | 86.3 +- 4.4 | 85.0 +- 5.0" in page


def test_the_hopper_finding_compares_returns_not_percentages(tmp_path):
    (tmp_path / "plan.toml").write_text(
        """
[[finding]]
id = "hopper"
title = "Hoppers"
claim = "HCP-I beats PPO"
paper = "none"

[[cells]]
finding = "hopper"
split = "hopper"
algorithms = ["ppo", "hcp-i-ppo"]
seeds = [0, 1, 2]
"""
    )
    plan = load_plan(tmp_path / "plan.toml")
    rows = []
    for algorithm, mean in (("ppo", 1000.0), ("hcp-i-ppo", 1500.0)):
        row = _row(algorithm, "test:hopper", mean, low=mean - 50, high=mean + 50)
        rows.append({**row, "task": "hopper", "split": "hopper", "metric": "return", "budget_episodes": "",
                     "record": row["record"].replace("reacher", "hopper")})  # fmt: skip
    write_rows(tmp_path / "hopper.csv", rows)
    page = render_page(plan, tmp_path)
    assert "| Hoppers | hopper | reproduced |" in page
    assert "| **test:hopper** (held out) | 1000.0 +- 0.0 (IQM 1000.0 [950.0, 1050.0], 3 seeds) | 1500.0 +-" in page
    rows[1].update(mean="1020.0", iqm="1020.0", iqm_low="970.0", iqm_high="1070.0")
    write_rows(tmp_path / "hopper.csv", rows)
    assert "| Hoppers | hopper | not reproduced |" in render_page(plan, tmp_path)  # the intervals overlap
