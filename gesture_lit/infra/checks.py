"""Checks of the numbers a function or command is given, shared so that each reads and fails alike."""

from __future__ import annotations

import os
from numbers import Integral

import numpy as np


def check_integer(
    value: object,
    name: str,
    minimum: int | None = 1,
    where: str | None = None,
    error: type[Exception] = ValueError,
) -> int:
    """`value` as an int: an integer (numpy's included, a bool not) of at least `minimum` (None: any).

    Otherwise raises `error`: "<where>: <name> must be an integer >= <minimum>, got <value>" (without
    "<where>: " where `where` is None).
    """
    if (
        isinstance(value, bool)
        or not isinstance(value, Integral)
        or (minimum is not None and value < minimum)
    ):
        bound = "" if minimum is None else f" >= {minimum}"
        prefix = "" if where is None else f"{where}: "
        raise error(f"{prefix}{name} must be an integer{bound}, got {value!r}")
    return int(value)


def load_numbers(path: str | os.PathLike) -> np.ndarray:
    """The array of a .npy file of real numbers (integers or floats), read without pickle.

    The header's shape and dtype are checked before the array is allocated: a file whose header claims more
    bytes than it holds (a 5 KB file may claim 1.2 TiB), a bool, complex or object array, or a file that is not
    a .npy raise ValueError naming the file.
    """
    try:
        with open(path, "rb") as handle:
            version = np.lib.format.read_magic(handle)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(handle)
            else:
                shape, _, dtype = np.lib.format.read_array_header_2_0(handle)
            held = os.fstat(handle.fileno()).st_size - handle.tell()
    except (OSError, ValueError) as error:
        raise ValueError(f"{path}: cannot read it as a .npy array ({error})") from None
    if not (np.issubdtype(dtype, np.integer) or np.issubdtype(dtype, np.floating)):
        raise ValueError(f"{path}: an array of {dtype} values, expected real numbers")
    claimed = int(np.prod(shape, dtype=object)) * dtype.itemsize
    if claimed > held:
        raise ValueError(
            f"{path}: its header claims shape {shape} ({claimed} bytes), the file holds {held} bytes"
        )
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError) as error:
        raise ValueError(f"{path}: cannot read it as a .npy array ({error})") from None
