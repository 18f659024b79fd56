"""Checkpoint files: one `torch.save` dict per algorithm, read back with `weights_only=True`.

A checkpoint names its algorithm, so that loading one algorithm's file as another's fails with
a clear error instead of a shape mismatch deep in a network. The write is atomic (a temporary
file renamed into place), so an interrupted save leaves the previous checkpoint intact.

What a checkpoint may hold is what loading with `weights_only=True` reads back: tensors, numpy
arrays and numpy scalars (saved as tensors, marked, and given back as numpy), None, bool, int,
float, complex, str and bytes, and lists, tuples and dicts of these (dict keys str or int, as
an optimiser's `state_dict` has them). Anything else is refused when it is saved, with the key
that holds it, rather than when every later `eval` would fail to read the file.
"""

from __future__ import annotations

import zipfile
from collections import OrderedDict
from pathlib import Path
from typing import Any

from hcp_bench.files import atomic_path

FORMAT = 1
"""Version of the checkpoint layout."""
PAYLOAD_TYPES = {"algorithm": str, "config": dict, "seed": int, "state": dict}
"""What a checkpoint holds beside its format."""
NUMPY_ARRAY = "__hcp_bench_numpy_array__"
"""A numpy array is saved as `{NUMPY_ARRAY: tensor}`, and read back as the array."""
NUMPY_SCALAR = "__hcp_bench_numpy_scalar__"
"""A numpy scalar (`np.float32(1.5)`) is saved as `{NUMPY_SCALAR: 0-d tensor}`, and read back as it."""
PLAIN = (type(None), bool, int, float, complex, str, bytes)
"""The Python values a checkpoint holds as they are."""
KEYS = (str, int)
"""The types of a dict's keys that a checkpoint holds."""


def write_checkpoint(
    path: str | Path, algorithm: str, config: dict[str, Any], seed: int, state: dict[str, Any]
) -> Path:
    """Writes `algorithm`'s checkpoint to `path` (atomically) and returns the path; a ValueError
    naming the key path (`state['buffer']['obs']`) of a value a checkpoint cannot hold."""
    import torch

    path = Path(path)
    config, state = storable(config, "config"), storable(state, "state")
    payload = {"format": FORMAT, "algorithm": algorithm, "config": config, "seed": seed, "state": state}
    with atomic_path(path) as temporary:
        torch.save(payload, temporary)
    return path


def storable(value: Any, where: str) -> Any:
    """`value` as a checkpoint holds it: numpy arrays and scalars as marked tensors, the rest as
    it is (the same object where nothing in it changes, so a module's `state_dict` keeps its
    metadata). A ValueError naming `where` and the key path for any value it cannot hold."""
    import numpy as np
    import torch

    if isinstance(value, torch.Tensor):
        return value
    if isinstance(value, (np.ndarray, np.generic)):
        return {NUMPY_SCALAR if isinstance(value, np.generic) else NUMPY_ARRAY: _tensor_of(value, where)}
    if type(value) in PLAIN:
        return value
    if type(value) in (dict, OrderedDict):
        for key in value:
            if type(key) not in KEYS:
                raise ValueError(
                    f"cannot save {where}: its key {key!r} is a {type(key).__name__} (a checkpoint's dict keys are "
                    "str or int)"
                )
        items = {key: storable(item, f"{where}[{key!r}]") for key, item in value.items()}
        if all(items[key] is item for key, item in value.items()):
            return value
        return type(value)(items)
    if type(value) in (list, tuple, torch.Size):
        items = [storable(item, f"{where}[{index}]") for index, item in enumerate(value)]
        if all(new is old for new, old in zip(items, value)):
            return value
        return type(value)(items)
    raise ValueError(
        f"cannot save {where}: it is a {_type_name(value)}; a checkpoint holds tensors, numpy arrays, None, bool, "
        "int, float, str, bytes, and lists, tuples and dicts of them (convert it in state_dict, and back in "
        "load_state_dict)"
    )


def restored(value: Any) -> Any:
    """`value` as read from a checkpoint, with its marked tensors given back as numpy arrays
    and scalars (the same object where nothing in it was marked)."""
    if type(value) in (dict, OrderedDict):
        if len(value) == 1 and (NUMPY_ARRAY in value or NUMPY_SCALAR in value):
            ((mark, tensor),) = value.items()
            array = tensor.numpy()
            return array[()] if mark == NUMPY_SCALAR else array
        items = {key: restored(item) for key, item in value.items()}
        return value if all(items[key] is item for key, item in value.items()) else type(value)(items)
    if type(value) in (list, tuple):
        items = [restored(item) for item in value]
        return value if all(new is old for new, old in zip(items, value)) else type(value)(items)
    return value


def _tensor_of(value: Any, where: str) -> Any:
    """A numpy array or scalar as a tensor of its dtype (a copy where torch cannot share its
    memory: negative strides, a foreign byte order)."""
    import numpy as np
    import torch

    array = np.asarray(value)
    if not array.dtype.isnative:
        array = array.astype(array.dtype.newbyteorder("="))
    if not array.flags.c_contiguous:  # (not `np.ascontiguousarray`, which makes a scalar 1-d)
        array = array.copy(order="C")
    try:
        return torch.from_numpy(array)
    except TypeError:  # strings, objects, dates: dtypes torch has no tensor of
        raise ValueError(
            f"cannot save {where}: it is a {_type_name(value)} of dtype {array.dtype}, which a checkpoint cannot "
            "hold (numbers and bools only)"
        ) from None


def _type_name(value: Any) -> str:
    kind = type(value)
    return kind.__qualname__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__qualname__}"


def read_checkpoint(path: str | Path, algorithm: str) -> dict[str, Any]:
    """The checkpoint at `path`, which must be `algorithm`'s (written under its name of today or
    a former one, `hcp_bench.algorithms.renames`), with its numpy values given back as numpy."""
    import torch

    from hcp_bench.algorithms.renames import former_names

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # truncated, corrupt, or not a torch file: unpickling fails in many ways
        raise ValueError(f"{path} cannot be read: {_what_failed(path, error)}") from error
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{path} is not an hcp-bench checkpoint (format {FORMAT})")
    wrong = [key for key, kind in PAYLOAD_TYPES.items() if not isinstance(payload.get(key), kind)]
    if wrong:
        raise ValueError(f"{path} is not an hcp-bench checkpoint: it lacks {wrong} as written")
    if payload["algorithm"] not in (algorithm, *former_names(algorithm)):
        raise ValueError(f"{path} is a checkpoint of {payload['algorithm']!r}, not of {algorithm!r}")
    return {**payload, "config": restored(payload["config"]), "state": restored(payload["state"])}


ZIP_MAGIC = b"PK\x03\x04"
"""How a file `torch.save` writes begins (a zip archive)."""
PICKLE_MAGIC = b"\x80"
"""How a pickle begins (torch's legacy format, or a plain pickle)."""


def _what_failed(path: Path, error: Exception) -> str:
    """Why `torch.load` could not read `path`, in one line: empty, cut off, not a torch file at
    all, or a torch file that holds what `weights_only=True` refuses. Torch's own refusal is a
    page that suggests loading with `weights_only=False`, which is not advice to give for a
    broken file."""
    import pickle

    with path.open("rb") as stream:
        head = stream.read(64)
    size = path.stat().st_size
    if size == 0:
        return "it is empty (0 bytes: its write never happened, or was cut off at once)"
    if head.startswith(ZIP_MAGIC):
        try:
            with zipfile.ZipFile(path) as archive:
                names = archive.namelist()
                damaged = archive.testzip()
        except (zipfile.BadZipFile, OSError, EOFError):
            return _cut_off(size)
        if not any(name.endswith("/data.pkl") or name == "data.pkl" for name in names):
            return "it is a zip archive, but not a torch file (no data.pkl)"
        if damaged is not None:
            return f"it is corrupt (its part {damaged} does not match its checksum)"
    elif not head.startswith(PICKLE_MAGIC):
        return f"it is not a torch file at all ({_looks_like(head)})"
    if isinstance(error, pickle.UnpicklingError):
        return (
            "it holds values other than tensors, numpy arrays and plain Python values, which loading with "
            "weights_only=True refuses (not a checkpoint hcp-bench wrote)"
        )
    if isinstance(error, EOFError):
        return _cut_off(size)
    lines = str(error).strip().splitlines()
    return f"{type(error).__name__}: {lines[0]}" if lines else type(error).__name__


def _cut_off(size: int) -> str:
    return f"it is cut off ({size} bytes of a torch file whose end is missing: truncated while written or copied)"


def _looks_like(head: bytes) -> str:
    """What a file that begins with `head` looks like, for a message: text, or bytes."""
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        return f"it begins with the bytes {head[:8]!r}"
    first = text.strip().splitlines()[0][:40] if text.strip() else ""
    return f"it is text, beginning {first!r}" if first.isprintable() else f"it begins with the bytes {head[:8]!r}"
