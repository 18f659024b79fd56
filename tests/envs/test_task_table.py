"""The table of tasks: every split's tasks are in it, and each entry makes the env it names."""

import pytest

from hcp_bench.envs.tasks import TASKS, get_task, manipulator_tasks
from hcp_bench.robots.splits import list_splits, load_split


def test_every_split_names_tasks_of_the_table():
    for name in list_splits():
        assert set(load_split(name).tasks) <= set(TASKS), name


@pytest.mark.parametrize("name", list(TASKS))
def test_each_task_makes_its_env(name):
    task = get_task(name)
    robot = "hopper-test-0000" if task.family == "hopper" else "I-test-0000"
    env = task.make(robot=robot)
    try:
        assert env.unwrapped.task == name
        assert env.unwrapped.family == task.family
        assert env.spec.id == task.env_id
    finally:
        env.close()


def test_an_unknown_task_lists_the_known_ones():
    with pytest.raises(ValueError, match=r"task: expected one of \['reacher', 'peg-fixed', 'peg-random', 'hopper'\]"):
        get_task("pushing")
    assert manipulator_tasks() == ("reacher", "peg-fixed", "peg-random")
