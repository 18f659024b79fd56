"""Checkpoint files: one `torch.save` dict per algorithm, read back with `weights_only=True`.

A checkpoint names its algorithm, so that loading one algorithm's file as another's fails with
a clear error instead of a shape mismatch deep in a network. The write is atomic (a temporary
file renamed into place), so an interrupted save leaves the previous checkpoint intact.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hcp_bench.files import atomic_path

FORMAT = 1
"""Version of the checkpoint layout."""
PAYLOAD_TYPES = {"algorithm": str, "config": dict, "seed": int, "state": dict}
"""What a checkpoint holds beside its format."""


def write_checkpoint(
    path: str | Path, algorithm: str, config: dict[str, Any], seed: int, state: dict[str, Any]
) -> Path:
    """Writes `algorithm`'s checkpoint to `path` (atomically) and returns the path."""
    import torch

    path = Path(path)
    payload = {"format": FORMAT, "algorithm": algorithm, "config": config, "seed": seed, "state": state}
    with atomic_path(path) as temporary:
        torch.save(payload, temporary)
    return path


def read_checkpoint(path: str | Path, algorithm: str) -> dict[str, Any]:
    """The checkpoint at `path`, which must be `algorithm`'s (written under its name of today or
    a former one, `hcp_bench.algorithms.renames`)."""
    import torch

    from hcp_bench.algorithms.renames import former_names

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # truncated, corrupt, or not a torch file: unpickling fails in many ways
        raise ValueError(f"{path} cannot be read: {_what_failed(error)}") from error
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{path} is not an hcp-bench checkpoint (format {FORMAT})")
    wrong = [key for key, kind in PAYLOAD_TYPES.items() if not isinstance(payload.get(key), kind)]
    if wrong:
        raise ValueError(f"{path} is not an hcp-bench checkpoint: it lacks {wrong} as written")
    if payload["algorithm"] not in (algorithm, *former_names(algorithm)):
        raise ValueError(f"{path} is a checkpoint of {payload['algorithm']!r}, not of {algorithm!r}")
    return payload


def _what_failed(error: Exception) -> str:
    """`torch.load`'s error in one line. Its refusal under `weights_only` is a page that
    suggests loading with `weights_only=False`, which is not advice to give for a broken file."""
    import pickle

    if isinstance(error, pickle.UnpicklingError):
        return "not a file torch loads with weights_only=True (corrupt, or not an hcp-bench checkpoint)"
    if isinstance(error, EOFError):
        return "it ends early (empty, or cut off while written)"
    lines = str(error).strip().splitlines()
    return f"{type(error).__name__}: {lines[0]}" if lines else type(error).__name__
