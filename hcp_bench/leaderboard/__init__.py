"""Leaderboards: rows from finished runs (`build`), written out as CSV or Markdown (`export`)."""

from hcp_bench.leaderboard.build import COLUMNS, build, leaderboard_rows
from hcp_bench.leaderboard.export import export

__all__ = ["COLUMNS", "build", "export", "leaderboard_rows"]
