"""JSON descriptions of what SB3 would pickle into a model file: spaces, schedules, classes.

SB3's ``save`` stores any attribute that JSON cannot hold as a cloudpickle payload, and its
``load`` unpickles it: loading a model file from someone else can run any code. EQ's model
files describe these attributes instead (a dict tagged ``":eqsb3:"``), and :func:`read_model_data`
reads a zip's ``data`` without unpickling anything, so that the loader can decide, field by
field, what to build and what to refuse.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import sys
import zipfile
import zlib
from collections.abc import Mapping
from typing import IO, Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, LinearSchedule

TAG = ":eqsb3:"
#: What loading a damaged model file can raise, through SB3's loader, zipfile, torch or EQ's
#: checks (for any SB3 algorithm: the trainer and ``eqsb3.enjoy`` report these as one line).
LOAD_ERRORS: tuple[type[BaseException], ...] = (
    ValueError,
    KeyError,
    TypeError,
    OSError,
    EOFError,
    RuntimeError,
    AssertionError,
    pickle.UnpicklingError,
    zipfile.BadZipFile,
    zlib.error,
)
PICKLED = ":serialized:"  # SB3's marker of a cloudpickle payload


class ModelFileError(ValueError):
    """A model file that cannot be loaded (damaged, or holding a pickle that was not allowed).

    Its message is one line that starts with the file's name.
    """


def is_pickled(value: Any) -> bool:
    """Whether a field of a model's ``data`` is an SB3 cloudpickle payload."""
    return isinstance(value, dict) and PICKLED in value


def is_described(value: Any) -> bool:
    """Whether a field of a model's ``data`` is a description written by this module."""
    return isinstance(value, dict) and TAG in value


# ----------------------------------------------------------------------------- writing
def describe_space(space: spaces.Space) -> dict[str, Any] | None:
    """A JSON description of a ``Box`` or ``Discrete`` space (None for other spaces)."""
    if isinstance(space, spaces.Box):
        return {
            TAG: "Box",
            "low": space.low.tolist(),
            "high": space.high.tolist(),
            "shape": list(space.shape),
            "dtype": str(space.dtype),
        }
    if isinstance(space, spaces.Discrete):
        return {TAG: "Discrete", "n": int(space.n), "start": int(space.start)}
    return None


def describe_schedule(value: Any) -> float | dict[str, Any] | None:
    """A float, or a JSON description of SB3's constant and linear schedules (None for any
    other callable: a user's function cannot be described, only pickled)."""
    if isinstance(value, FloatSchedule):
        value = value.value_schedule
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, ConstantSchedule):
        return {TAG: "ConstantSchedule", "val": float(value.val)}
    if isinstance(value, LinearSchedule):
        return {
            TAG: "LinearSchedule",
            "start": float(value.start),
            "end": float(value.end),
            "end_fraction": float(value.end_fraction),
        }
    return None


def describe_class(cls: type, aliases: Mapping[str, type]) -> dict[str, Any]:
    """A class by its alias (e.g. ``RBFPolicy``) or its ``module:qualname``."""
    for alias, known in aliases.items():
        if known is cls:
            return {TAG: "class", "name": alias}
    return {TAG: "class", "name": f"{cls.__module__}:{cls.__qualname__}"}


# ----------------------------------------------------------------------------- reading
def build(value: dict[str, Any], aliases: Mapping[str, type], base: type) -> Any:
    """The object a description stands for.

    A class is found among ``aliases`` or in a module that is already imported (nothing is
    imported on a file's say-so), and must be a subclass of ``base``.

    :raises ValueError: on a malformed or unknown description
    """
    kind = value[TAG]
    if kind == "Box":
        dtype = np.dtype(value["dtype"])
        if dtype.kind != "f":
            raise ValueError(f"a Box of dtype {dtype} (EQ's spaces are float)")
        low, high = (np.asarray(value[k], dtype=dtype) for k in ("low", "high"))
        return spaces.Box(low=low, high=high, shape=tuple(int(n) for n in value["shape"]), dtype=dtype)
    if kind == "Discrete":
        return spaces.Discrete(int(value["n"]), start=int(value["start"]))
    if kind == "ConstantSchedule":
        return ConstantSchedule(float(value["val"]))
    if kind == "LinearSchedule":
        return LinearSchedule(float(value["start"]), float(value["end"]), float(value["end_fraction"]))
    if kind == "class":
        name = str(value["name"])
        if name in aliases:
            return aliases[name]
        module_name, _, qualname = name.partition(":")
        module = sys.modules.get(module_name)
        found: Any = module
        for part in qualname.split(".") if module is not None and qualname else []:
            found = getattr(found, part, None)
        if not (isinstance(found, type) and issubclass(found, base)):
            raise ValueError(f"class {name!r} is not a {base.__name__} of an imported module")
        return found
    raise ValueError(f"unknown description {kind!r}")


def source_name(path: str | os.PathLike[str] | IO[bytes]) -> str:
    """How error messages name a model file."""
    if isinstance(path, str | os.PathLike):
        return str(path)
    return str(getattr(path, "name", "<model file>"))


def read_model_data(path: str | os.PathLike[str] | IO[bytes]) -> dict[str, Any]:
    """The ``data`` of an SB3 model zip as plain JSON, after checking the whole archive.

    Every member's checksum is verified and every ``.pth`` member is opened with
    ``weights_only=True`` (plain tensors only); nothing is unpickled.

    :param path: a model ``.zip`` (or a binary file object, rewound afterwards)
    :return: the decoded JSON of its ``data`` member
    :raises ModelFileError: when the file is missing, truncated, corrupted or not a model
    """
    name = source_name(path)
    try:
        if isinstance(path, str | os.PathLike):
            with open(path, "rb") as fh:
                raw = fh.read()
        else:
            start = path.tell()
            raw = path.read()
            path.seek(start)
        with zipfile.ZipFile(io.BytesIO(raw)) as archive:
            bad = archive.testzip()
            if bad is not None:
                raise ModelFileError(f"{name}: corrupted archive member {bad!r} (checksum mismatch)")
            names = archive.namelist()
            if "data" not in names:
                raise ModelFileError(f"{name}: not an SB3 model file (no 'data' member)")
            for member in names:
                if member.endswith(".pth"):
                    try:
                        th.load(io.BytesIO(archive.read(member)), map_location="cpu", weights_only=True)
                    except Exception as exc:  # torch raises many types for a bad tensor file
                        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
                        message = f"{name}: {member} is not a plain tensor file ({first})"
                        raise ModelFileError(message) from None
            data = json.loads(archive.read("data").decode("utf-8"))
    except ModelFileError:
        raise
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error, UnicodeDecodeError, ValueError) as exc:
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise ModelFileError(f"{name}: not a readable model file ({text})") from None
    if not isinstance(data, dict):
        raise ModelFileError(f"{name}: not an SB3 model file ('data' is not a JSON object)")
    return data
