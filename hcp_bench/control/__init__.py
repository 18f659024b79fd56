"""Model-based control with the true robot model: the oracle (the ceiling of every leaderboard)."""

from hcp_bench.control.oracle import OracleController

__all__ = ["OracleController"]
