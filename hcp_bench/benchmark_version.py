"""The benchmark's version, apart from the definition it versions so that anything may read it
(run directories record it, board rows carry it) without importing what the definition reads."""

BENCHMARK_VERSION = "1.0"
"""The benchmark's version, which every leaderboard row carries (`benchmark_version`): a change
to an env's semantics, a split, a preset or the protocol bumps it, and CHANGELOG.md says what
changed. tests/leaderboard/test_benchmark_version.py pins a hash of what it covers beside it."""
