"""Issue 34: what a checkpoint holds is checked when it is saved, not when every later `eval`
fails to read it. A plug-in's numpy arrays come back as numpy arrays; a value the file cannot
hold is refused at save, naming its key; a file that cannot be read says why in one line."""

from dataclasses import dataclass

import numpy as np
import pytest

from hcp_bench.algorithms import Algorithm
from hcp_bench.algorithms.checkpoint import read_checkpoint, write_checkpoint
from tests.algorithms.test_reference_rows import _reacher


@dataclass(frozen=True, kw_only=True)
class _LinearConfig:
    scale: float = 0.5
    hidden: tuple[int, ...] = (4, 4)


class _NumpyPolicy(Algorithm):
    """A plug-in as a user writes one: its state is numpy (weights, a buffer, an RNG's state)."""

    name = "numpy-policy"
    conditions_on = "nothing"
    Config = _LinearConfig

    def __init__(self, config, env_factory, *, seed=0, device="cpu"):
        super().__init__(config, env_factory, seed=seed, device=device)
        self.rng = np.random.default_rng(seed)
        self.weights = self.rng.normal(size=(7, 3)).astype(np.float32)
        self.buffer = {"obs": self.rng.normal(size=(5, 3)), "done": np.array([True, False, True, False, False])}
        self.best = np.float64(-1.25)
        self.steps = np.int64(40)
        self.extra = {"history": [1.5, None, "text", (2, 3)], "flag": True, "count": 3, "raw": b"\x00\x01"}

    def train(self, budget, callback=None):
        pass

    def act(self, observation):
        return np.zeros(7, dtype=np.float32)

    def state_dict(self):
        return {
            "weights": self.weights,
            "reversed": self.weights[:, ::-1],  # negative strides: copied, not refused
            "big_endian": np.arange(3, dtype=">f4"),
            "buffer": self.buffer,
            "best": self.best,
            "zero_d": np.array(2.5),  # a 0-d array stays an array, a scalar a scalar
            "steps": self.steps,
            "rng": self.rng.bit_generator.state,  # 128-bit ints
            "extra": self.extra,
        }

    def load_state_dict(self, state):
        self.loaded = state


def _assert_same(a, b, where="state"):
    assert type(a) is type(b), f"{where}: {type(a).__name__} came back as {type(b).__name__}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b), where
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for key in a:
            _assert_same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for index, (x, y) in enumerate(zip(a, b)):
            _assert_same(x, y, f"{where}[{index}]")
    else:
        assert a == b or (isinstance(a, np.generic) and a.dtype == b.dtype and a == b), where


def test_a_plugins_numpy_state_saves_and_loads_back_equal_types_too(tmp_path):
    algorithm = _NumpyPolicy(_LinearConfig(hidden=(8,)), _reacher, seed=4)
    state = algorithm.state_dict()
    path = algorithm.save(tmp_path / "checkpoint.pt")
    restored = _NumpyPolicy.load(path, _reacher)
    assert restored.config == algorithm.config and restored.seed == 4
    expected = {**state, "big_endian": state["big_endian"].astype("<f4")}  # the same values, in native order
    _assert_same(expected, restored.loaded)
    assert type(restored.loaded["best"]) is np.float64 and type(restored.loaded["steps"]) is np.int64
    fresh = np.random.default_rng(0)
    fresh.bit_generator.state = restored.loaded["rng"]
    assert fresh.normal() == np.random.default_rng(4).normal(size=7 * 3 + 5 * 3 + 1)[-1]


def test_tensors_and_a_modules_state_dict_are_saved_as_they_are(tmp_path):
    torch = pytest.importorskip("torch")
    module = torch.nn.Linear(3, 2)
    optimiser = torch.optim.Adam(module.parameters())
    module(torch.ones(1, 3)).sum().backward()
    optimiser.step()
    state = {
        "model": module.state_dict(),
        "optimiser": optimiser.state_dict(),
        "zip": torch.zeros(4, dtype=torch.uint8),
    }
    path = write_checkpoint(tmp_path / "checkpoint.pt", "linear", {}, 0, state)
    loaded = read_checkpoint(path, "linear")["state"]
    assert all(torch.equal(loaded["model"][key], value) for key, value in state["model"].items())
    assert list(loaded["optimiser"]["state"]) == [0, 1]  # an optimiser's int keys
    module.load_state_dict(loaded["model"])
    optimiser.load_state_dict(loaded["optimiser"])


class _Thing:
    pass


@pytest.mark.parametrize(
    "state, where, kind",
    [
        ({"buffer": {"seen": {1, 2}}}, "state['buffer']['seen']", "set"),
        ({"buffer": {"obs": [np.zeros(2), _Thing()]}}, "state['buffer']['obs'][1]", "_Thing"),
        ({"names": np.array(["a", "b"])}, "state['names']", "dtype <U1"),
        ({"table": {(1, 2): 3.0}}, "state['table']", "key (1, 2) is a tuple"),
        ({"when": np.datetime64("2026-01-01")}, "state['when']", "dtype datetime64"),
    ],
    ids=["set", "object", "strings", "tuple-key", "date"],
)
def test_a_value_a_checkpoint_cannot_hold_is_refused_at_save_naming_its_key(tmp_path, state, where, kind):
    path = tmp_path / "checkpoint.pt"
    with pytest.raises(ValueError, match="cannot save") as caught:
        write_checkpoint(path, "numpy-policy", {}, 0, state)
    message = str(caught.value)
    assert where in message and kind in message and len(message.splitlines()) == 1
    assert not path.exists()  # nothing half-written: the next eval would have refused it


def test_a_config_that_cannot_be_saved_names_its_field(tmp_path):
    with pytest.raises(ValueError, match=r"cannot save config\['schedule'\]: it is a function"):
        write_checkpoint(tmp_path / "checkpoint.pt", "numpy-policy", {"schedule": lambda t: t}, 0, {})


@pytest.fixture
def saved(tmp_path):
    algorithm = _NumpyPolicy(_LinearConfig(), _reacher)
    return algorithm.save(tmp_path / "checkpoint.pt")


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda data: data[: len(data) // 2], "it is cut off ("),
        (lambda data: data[:-10], "it is cut off ("),
        (lambda data: b"", "it is empty (0 bytes"),
        (lambda data: b"step,success\n1,0.5\n", "it is not a torch file at all (it is text, beginning 'step,success')"),
        (lambda data: b"\x07\x13\xfe" * 20, "it is not a torch file at all (it begins with the bytes"),
    ],
    ids=["truncated", "truncated-end", "empty", "text", "bytes"],
)
def test_a_file_that_cannot_be_read_says_why_in_one_line(saved, damage, message):
    saved.write_bytes(damage(saved.read_bytes()))
    with pytest.raises(ValueError) as caught:
        _NumpyPolicy.load(saved, _reacher)
    text = str(caught.value)
    assert text.startswith(f"{saved} cannot be read: {message}") and len(text.splitlines()) == 1
    assert "weights_only=False" not in text


def test_a_zip_that_is_not_a_torch_file_and_a_checkpoint_of_another_algorithm_say_so(saved, tmp_path):
    import zipfile

    archive = tmp_path / "archive.pt"
    with zipfile.ZipFile(archive, "w") as stream:
        stream.writestr("notes.txt", "hello")
    with pytest.raises(ValueError, match=r"cannot be read: it is a zip archive, but not a torch file"):
        read_checkpoint(archive, "numpy-policy")
    with pytest.raises(ValueError, match=r"is a checkpoint of 'numpy-policy', not of 'zero-action'"):
        read_checkpoint(saved, "zero-action")
