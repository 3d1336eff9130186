"""Checks of the numbers a function or command is given, shared so that each reads and fails alike."""

from __future__ import annotations

from numbers import Integral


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
