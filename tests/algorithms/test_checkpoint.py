"""Checkpoint files are read with `weights_only=True`: a pickle that would run code is refused,
and the file is not unpickled as a whole."""

import pytest

from hcp_bench.algorithms.checkpoint import FORMAT, read_checkpoint
from tests.algorithms.test_reference_rows import _reacher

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


def test_an_error_while_loading_that_is_not_the_files_keeps_its_traceback(tmp_path, monkeypatch):
    """A state of other shapes is the file's fault (one line); out of memory is not."""
    from hcp_bench.algorithms import get_algorithm

    random_rows = get_algorithm("random")
    path = tmp_path / "checkpoint.pt"
    torch = pytest.importorskip("torch")
    torch.save({"format": FORMAT, "algorithm": "random", "config": {}, "seed": 0, "state": {}}, path)
    for message, raised in (
        ("Error(s) in loading state_dict for Actor: size mismatch", ValueError),
        ("CUDA out of memory", RuntimeError),
    ):

        def fails(self, state, message=message):
            raise RuntimeError(message)

        monkeypatch.setattr(random_rows, "load_state_dict", fails)
        with pytest.raises(raised) as caught:
            random_rows.load(path, _reacher)
        assert (str(path) in str(caught.value)) == (raised is ValueError)
