"""`hcp-bench campaign`: a tiny plan worked through, stopped and resumed at every step, on two
workers, with a cell that fails and a cell whose run folder was lost."""

import shutil

import pytest

from hcp_bench.campaign.plan import load_plan
from hcp_bench.campaign.run import run_campaign
from hcp_bench.campaign.state import PARTLY, RECORDED, TO_DO, campaign_states, cell_state, record_of_cell
from hcp_bench.campaign.worker import run_cell
from hcp_bench.leaderboard.build import read_rows
from hcp_bench.runner.records import verify_record

PLAN = """
version = 1
stage_every_episodes = 5

[cost]
reacher = { episode_s = 0.5, test_pool_h = 0.01 }

[[finding]]
id = "zero-shot"
title = "A tiny finding"
claim = "it runs"
paper = "none"

[[cells]]
finding = "zero-shot"
split = "reacher-E"
algorithms = ["hcp-e", "ddpg-her"]
seeds = [0]
preset = "smoke"
episodes = 10
"""
FAILING = """
[[cells]]
finding = "zero-shot"
split = "hopper"
algorithms = ["ddpg-her"]
seeds = [0]
preset = "smoke"
episodes = 10
"""


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "plan.toml"
    path.write_text(PLAN)
    boards, runs = tmp_path / "boards", tmp_path / "runs"
    boards.mkdir()
    return load_plan(path), boards, runs


def test_the_plan_expands_its_groups_and_every_cell_starts_to_do(tiny):
    plan, boards, runs = tiny
    states = campaign_states(plan, boards, runs)
    assert [s.cell.id for s in states] == ["hcp-e-reacher-E-seed0", "ddpg-her-reacher-E-seed0"]
    assert {s.state for s in states} == {TO_DO} and all(s.expected_hours > 0 for s in states)


def test_a_cell_stops_at_every_step_and_goes_on_from_each_until_it_is_recorded(tiny):
    plan, boards, runs = tiny
    cell = plan.cells[0]
    steps = 0
    while not run_cell(cell, plan, boards, runs, deadline=0.0):  # the deadline has passed: one step each time
        steps += 1
        state = cell_state(cell, plan, boards, runs)
        assert state.state == PARTLY, state
        assert (boards / "stages" / cell.id / "stage.pt").is_file()  # what a lost machine would keep
        assert not any(boards.glob("*.csv"))  # nothing half-done on the boards
        assert steps < 20
    assert steps == 1 + 1 + 8  # a training chunk, then the last chunk, then a pool at a time (9 pools)
    state = cell_state(cell, plan, boards, runs)
    assert state.state == RECORDED and not (boards / "stages" / cell.id).exists()
    record = record_of_cell(cell, boards)
    verify_record(record)
    rows = read_rows(boards / "reacher.csv")
    assert len(rows) == 9 and all(row["record"] == f"records/reacher/{record.name}" for row in rows)


def test_a_cell_whose_run_folder_is_lost_goes_on_from_its_stage_record(tiny):
    plan, boards, runs = tiny
    cell = plan.cells[0]
    assert not run_cell(cell, plan, boards, runs, deadline=0.0)  # stopped at episode 5, its stage written
    shutil.rmtree(runs)  # a fresh machine: only what git holds
    assert cell_state(cell, plan, boards, runs).state == PARTLY
    assert run_cell(cell, plan, boards, runs)
    rows = read_rows(boards / "reacher.csv")
    assert rows and all(row["stage_restarts"] == "seed 0 at 5 episodes, 1000 steps (empty replay)" for row in rows)


def test_two_workers_go_through_the_plan_and_a_failing_cell_does_not_stop_the_others(tiny, tmp_path):
    plan, boards, runs = tiny
    plan.path.write_text(PLAN + FAILING)
    plan = load_plan(plan.path)
    lines = []
    outcomes = run_campaign(plan, boards, runs, workers=2, hours=1.0, report=lines.append, poll_seconds=0.2)
    assert outcomes["hcp-e-reacher-E-seed0"] == outcomes["ddpg-her-reacher-E-seed0"] == RECORDED
    assert outcomes["ddpg-her-hopper-seed0"].startswith("failed")
    assert any("ddpg-her-hopper-seed0: failed" in line for line in lines)
    assert "cannot train on hopper" in (runs / "ddpg-her-hopper-seed0" / "campaign.log").read_text()
    states = {s.cell.id: s.state for s in campaign_states(plan, boards, runs)}
    assert states == {
        "hcp-e-reacher-E-seed0": RECORDED,
        "ddpg-her-reacher-E-seed0": RECORDED,
        "ddpg-her-hopper-seed0": TO_DO,
    }
    again = run_campaign(plan, boards, runs, workers=2, hours=1.0, report=lines.append, poll_seconds=0.2)
    assert list(again) == ["ddpg-her-hopper-seed0"]  # the recorded cells are not run again


def test_a_finetune_cell_fine_tunes_the_record_whose_held_out_pool_scored_lowest(tiny):
    import json

    plan, boards, runs = tiny
    plan.path.write_text(
        PLAN
        + """
[[cells]]
finding = "zero-shot"
kind = "finetune"
record_of = { finding = ["zero-shot"], algorithm = "hcp-e" }
algorithms = ["hcp-e"]
seeds = [0]
episodes = 2
"""
    )
    plan = load_plan(plan.path)
    finetune = plan.cell("finetune-hcp-e-seed0")
    assert cell_state(finetune, plan, boards, runs).state == TO_DO
    assert run_cell(plan.cell("hcp-e-reacher-E-seed0"), plan, boards, runs)
    assert run_cell(finetune, plan, boards, runs)
    assert cell_state(finetune, plan, boards, runs).state == RECORDED
    result = json.loads((boards / "results" / "finetune-hcp-e-seed0.json").read_text())
    assert result["pool"] == "test:E" and set(result["arms"]) == {"pretrained", "scratch"}
    assert [episodes for episodes, _ in result["arms"]["scratch"]["curve"]] == [0, 1, 2]


def test_an_adapt_cell_scores_a_learned_embedding_as_it_is_and_after_adapting(tmp_path):
    import json

    plan_path = tmp_path / "plan.toml"
    plan_path.write_text(
        """
[[finding]]
id = "hopper"
title = "Hoppers"
claim = "c"
paper = "none"

[[cells]]
finding = "hopper"
split = "hopper"
algorithms = ["hcp-i-ppo"]
seeds = [0]
preset = "smoke"
steps = 512

[[cells]]
finding = "hopper"
kind = "adapt"
record_of = { finding = "hopper", algorithm = "hcp-i-ppo" }
split = "hopper"
algorithms = ["hcp-i-ppo"]
seeds = [0]
adapt_modes = ["embedding"]
adapt_episodes = 1
adapt_robots = 2
"""
    )
    plan, boards, runs = load_plan(plan_path), tmp_path / "boards", tmp_path / "runs"
    assert run_cell(plan.cell("hcp-i-ppo-hopper-seed0"), plan, boards, runs)
    adapt = plan.cell("adapt-hcp-i-ppo-hopper-seed0")
    assert run_cell(adapt, plan, boards, runs) and cell_state(adapt, plan, boards, runs).state == RECORDED
    result = json.loads((boards / "results" / f"{adapt.id}.json").read_text())
    assert set(result["results"]) == {"none", "embedding"} and result["pool"] == "test:hopper"
    assert [len(r["trials"][0]["robots"]) for r in result["results"].values()] == [2, 2]


def test_the_campaign_stops_what_runs_when_its_hours_are_up_and_goes_on_from_there_next_time(tiny):
    plan, boards, runs = tiny
    plan.path.write_text(PLAN.replace("episodes = 10", "episodes = 300"))  # longer than the hours given
    plan = load_plan(plan.path)
    lines = []
    only = {"hcp-e-reacher-E-seed0"}
    outcomes = run_campaign(
        plan, boards, runs, workers=1, hours=12 / 3600, only=only, report=lines.append, poll_seconds=0.2,
        margin_seconds=0,
    )  # fmt: skip
    assert outcomes["hcp-e-reacher-E-seed0"].startswith("stopped"), (outcomes, lines)
    assert cell_state(plan.cells[0], plan, boards, runs).state == PARTLY
    again = run_campaign(plan, boards, runs, workers=1, hours=1.0, only=only, report=lines.append, poll_seconds=0.2)
    assert again == {"hcp-e-reacher-E-seed0": RECORDED}
