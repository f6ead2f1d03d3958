"""Scenario overrides from Python values: ``{"env.shield_m": 40.0}`` becomes the command
line's ``env.shield_m=40.0`` (values written as TOML, so strings, lists and booleans keep
their types)."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any, Union

Overrides = Union[Mapping[str, Any], Sequence[str], None]


def _toml_value(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, Sequence):
        return "[" + ", ".join(_toml_value(key, v) for v in value) + "]"
    if isinstance(value, Mapping):  # an inline table, e.g. one `roster` entry
        return "{" + ", ".join(f"{k} = {_toml_value(key, v)}" for k, v in value.items()) + "}"
    if hasattr(value, "item"):  # a numpy scalar
        return _toml_value(key, value.item())
    raise ValueError(f"overrides: key `{key}`: cannot write a {type(value).__name__} as a scenario value")


def as_overrides(overrides: Overrides) -> list[str]:
    """``KEY=VALUE`` strings from a mapping, or the strings themselves."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [f"{k}={_toml_value(k, v)}" for k, v in overrides.items()]
    if isinstance(overrides, str):
        raise ValueError("overrides: expected a dict or a list of KEY=VALUE strings, got one string")
    out = []
    for o in overrides:
        if not isinstance(o, str) or "=" not in o:
            raise ValueError(f"overrides: `{o}`: expected KEY=VALUE")
        out.append(o)
    return out
