"""Checkpoint files are read with `weights_only=True`: a pickle that would run code is refused,
and the file is not unpickled as a whole."""

import pytest

from hcp_bench.algorithms.checkpoint import FORMAT, read_checkpoint

RAN = []


def _runs_when_unpickled():
    RAN.append(True)
    return "ran"


class _Sneaky:
    """Pickled as a call of `_runs_when_unpickled`: a full unpickler would make that call."""

    def __reduce__(self):
        return (_runs_when_unpickled, ())


def test_a_checkpoint_that_would_run_code_is_refused_without_running_it(tmp_path):
    import torch

    path = tmp_path / "checkpoint.pt"
    torch.save({"format": FORMAT, "algorithm": "ddpg-her", "config": {}, "seed": 0, "state": _Sneaky()}, path)
    with pytest.raises(ValueError, match="cannot be read"):
        read_checkpoint(path, "ddpg-her")
    assert RAN == []
    torch.load(path, weights_only=False)  # what the refusal prevents
    assert RAN == [True]
