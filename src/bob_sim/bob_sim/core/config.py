"""Dataclass configs from YAML mappings, with the checks YAML does not make.

PyYAML reads `5.0e6` as a string (YAML 1.1 wants `5.0e+6`); a typo'd key would
otherwise be ignored silently. `from_mapping` refuses unknown keys and coerces
each value to the type of the field's default.
"""
from __future__ import annotations

import dataclasses
import typing
from typing import Any, TypeVar

T = TypeVar("T")


def _scalar_of(hint: Any) -> Any:
    """A stand-in default for an `Optional[float]` (or int, bool) field whose default is
    None, so that its values are coerced too (`1e-4` from YAML is a string)."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    if typing.get_origin(hint) is typing.Union and len(args) == 1 and args[0] in (bool, int, float):
        return args[0]()
    return None


def _coerce(value: Any, default: Any, where: str) -> Any:
    if default is None or value is None:
        return value
    try:
        if isinstance(default, bool):
            if isinstance(value, str):
                return value.strip().lower() in ("1", "true", "yes", "on")
            return bool(value)
        if isinstance(default, int):
            return int(float(value)) if isinstance(value, str) else int(value)
        if isinstance(default, float):
            return float(value)
        if isinstance(default, tuple):
            return tuple(value)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: cannot read {value!r} as {type(default).__name__}") from None
    return value


def from_mapping(cls: type[T], data: dict, where: str, **overrides: Any) -> T:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    try:
        hints = typing.get_type_hints(cls)
    except (NameError, TypeError):          # an annotation this module cannot resolve: no hints
        hints = {}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ValueError(f"{where}: unknown settings {unknown}; known: {sorted(fields)}")
    values = {}
    for name, value in data.items():
        f = fields[name]
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        if default is None:
            default = _scalar_of(hints.get(name))
        values[name] = _coerce(value, default, f"{where}.{name}")
    values.update(overrides)
    return cls(**values)
