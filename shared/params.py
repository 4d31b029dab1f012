"""Declared parameters: a dataclass field with its documentation, its type and what it allows.

The config's sections and every advisor's own parameters are dataclasses of such fields
(`doc(text, default=..., gt=0, le=..., choices=...)`). One generic walk reads a mapping into
them (`merge`, refusing unknown keys and wrong types) and one checks every field against its
declared range (`check`). Every refusal is a `ConfigError` whose message is one line: the
field's dotted key, what it allows and the value given, e.g.
`explorer.cell_m: must be > 0, got 0`.

Not part of `shared.config` so that the advisors can declare their parameters with it without
importing the config they are part of.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any


class ConfigError(ValueError):
    """A setting that cannot be used; the message is one line naming the setting."""


@dataclass(frozen=True)
class Allowed:
    """What a field allows beyond its type. For a list, `lo`/`hi`/`choices` hold for every item
    and `min_items` bounds its length."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False  # lo itself is not allowed (> lo rather than >= lo)
    hi_open: bool = False
    choices: tuple | None = None
    min_items: int = 0

    def problem(self, value: Any) -> str | None:
        """Why `value` (one item) is not allowed, or None."""
        if self.choices is not None and value not in self.choices:
            allowed = ", ".join(str(c) if c != "" else repr(c) for c in self.choices)
            return f"must be one of {allowed}, got {show(value)}"
        low = self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo)
        high = self.hi is not None and (value >= self.hi if self.hi_open else value > self.hi)
        if low or high:
            return f"must be {self.describe()}, got {show(value)}"
        return None

    def describe(self) -> str:
        if self.lo is not None and self.hi is not None:
            return f"in {'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}"
        if self.lo is not None:
            return f"{'>' if self.lo_open else '>='} {self.lo:g}"
        if self.hi is not None:
            return f"{'<' if self.hi_open else '<='} {self.hi:g}"
        return "any value"

    @property
    def ranged(self) -> bool:
        return self.lo is not None or self.hi is not None or self.choices is not None


def show(value: Any) -> str:
    """A value as the user would type it (0 rather than 0.0)."""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return repr(value)


def doc(text: str, *, gt: float | None = None, ge: float | None = None, lt: float | None = None,
        le: float | None = None, choices: tuple | None = None, min_items: int = 0, **kw):
    """A field with its documentation (and paper section) and what it allows: `gt`/`ge` (greater
    than, or equal) and `lt`/`le` bound a number, or each number of a list; `choices` lists the
    allowed values; `min_items` is a list's least length. The rest (`default=...`) is
    `dataclasses.field`'s."""
    allowed = Allowed(gt if gt is not None else ge, lt if lt is not None else le, gt is not None, lt is not None,
                      tuple(choices) if choices is not None else None, min_items)
    return field(metadata={"doc": text, "allowed": allowed}, **kw)


def allowed_of(f: dataclasses.Field) -> Allowed:
    return f.metadata.get("allowed", Allowed())


def coerce(where: str, tp: Any, value: Any) -> Any:
    """`value` as type `tp` (bool, int, float, str or a list of one of them), else ConfigError."""
    origin = typing.get_origin(tp)
    if origin is list:
        (item,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        return [coerce(f"{where}[{k}]", item, v) for k, v in enumerate(value)]
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where}: expected true or false, got {value!r}")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ConfigError(f"{where}: expected an integer, got {value!r}")
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            return float(value)
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    if tp is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{where}: expected a string, got {value!r}")
    raise ConfigError(f"{where}: unsupported type {tp!r}")  # pragma: no cover


def merge(obj: Any, data: Any, prefix: str, special: typing.Callable | None = None) -> None:
    """Set the fields of dataclass `obj` from the mapping `data` (nested dataclasses from nested
    mappings). `special(obj, key, current, value, where)` may take a key over (or refuse it): it
    returns True when it did."""
    if not isinstance(data, dict):
        raise ConfigError(f"{prefix.rstrip('.') or 'the config'}: expected a mapping, got {data!r}")
    hints = typing.get_type_hints(type(obj))
    names = [f.name for f in dataclasses.fields(obj)]
    for key, value in data.items():
        where = f"{prefix}{key}"
        current = getattr(obj, key, None)
        if special is not None and special(obj, key, current, value, where):
            continue
        if key not in names:
            known = ", ".join(sorted(names)) or "none"
            raise ConfigError(f"{where}: unknown setting (known: {known})")
        if dataclasses.is_dataclass(current):
            merge(current, value, where + ".", special)
        else:
            setattr(obj, key, coerce(where, hints[key], value))


def check_fields(obj: Any, prefix: str) -> None:
    """Every scalar and list field of dataclass `obj` against what it allows (not nested ones)."""
    for f in dataclasses.fields(obj):
        value, allowed, where = getattr(obj, f.name), allowed_of(f), f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            continue
        if isinstance(value, list):
            if len(value) < allowed.min_items:
                raise ConfigError(f"{where}: must have at least {allowed.min_items} "
                                  f"item{'s' if allowed.min_items > 1 else ''}, got {show(value)}")
            for k, item in enumerate(value):
                if not dataclasses.is_dataclass(item) and (why := allowed.problem(item)):
                    raise ConfigError(f"{where}[{k}]: {why}")
        elif not isinstance(value, bool) and (why := allowed.problem(value)):
            raise ConfigError(f"{where}: {why}")


def rows(obj: Any, prefix: str) -> list[tuple[str, Any, dataclasses.Field]]:
    """(key, value, field) for every scalar and list field of `obj`, nested dataclasses walked."""
    out = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out += rows(value, f"{prefix}{f.name}.")
        else:
            out.append((f"{prefix}{f.name}", value, f))
    return out


@dataclass
class NoParams:
    """The parameters of an advisor that has none."""
