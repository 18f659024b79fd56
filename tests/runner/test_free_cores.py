"""The final test and eval take two processes by default where two cores are free."""

import os

from hcp_bench.runner.processes import free_cores


def test_two_workers_where_two_cores_are_free_and_one_where_they_are_busy(monkeypatch):
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    monkeypatch.setattr(os, "getloadavg", lambda: (0.2, 0.5, 0.5))
    assert free_cores() == 2
    monkeypatch.setattr(os, "getloadavg", lambda: (1.1, 0.5, 0.5))  # a training run on the other core
    assert free_cores() == 1
    monkeypatch.setattr(os, "getloadavg", lambda: (3.0, 3.0, 3.0))
    assert free_cores() == 1
    monkeypatch.setattr(os, "cpu_count", lambda: 16)
    assert free_cores() == 2  # at most two: the pools side by side, not more


def test_a_small_test_keeps_one_process(monkeypatch):
    import argparse

    from hcp_bench import cli

    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    monkeypatch.setattr(os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert cli._default_test_workers(argparse.Namespace(preset="smoke", resume=None)) == 1  # 1 x 2 robots
    assert cli._default_test_workers(argparse.Namespace(preset="cpu", resume=None)) == 2  # the paper's 10 x 100
