"""Parameter files and effect specifications, as compare, diagnose and the virtual lab take them."""
from __future__ import annotations

import json
from pathlib import Path

from beans import ContactParams
from beans.effects import REGISTRY
from calibration.errors import InputError
from calibration.paper import paper_params


def load_params(path: str | Path) -> ContactParams:
    """A calibration result (its ``params`` object is used) or a flat object of dotted keys, over the paper's
    calibrated values for any key it does not give."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"params file {str(path)!r}: no such file")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"params file {str(path)!r}: not valid JSON ({exc})") from None
    if isinstance(data, dict) and isinstance(data.get("params"), dict):
        data = data["params"]
    if not isinstance(data, dict):
        raise InputError(f"params file {str(path)!r}: expected a JSON object of dotted keys")
    values = {}
    for key, value in data.items():
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise InputError(f"params file {str(path)!r}: {key} = {value!r} is not a number")
        values[key] = float(value)
    base = {k: v for k, v in values.items() if not k.startswith("effects.")}
    try:
        return paper_params().with_values(base).with_values({k: v for k, v in values.items() if k.startswith("effects.")})
    except ValueError as exc:
        raise InputError(f"params file {str(path)!r}: {exc}") from None


def parse_effect(text: str) -> tuple[str, dict[str, float]]:
    """``NAME[:KEY=VALUE,...]`` -> (name, values given). Unknown names and keys raise ValueError."""
    name, _, rest = text.partition(":")
    name = name.strip()
    try:
        cls = REGISTRY.get(name)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    values = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, sep, value = item.partition("=")
        if not sep or key.strip() not in cls.parameters:
            raise InputError(f"effect {text!r}: {item!r} is not KEY=VALUE with KEY one of {', '.join(cls.parameters)}")
        try:
            values[key.strip()] = float(value)
        except ValueError:
            raise InputError(f"effect {text!r}: {key.strip()} = {value!r} is not a number") from None
    try:
        cls(**values)  # bounds check, naming the key
    except ValueError as exc:
        raise InputError(f"effect {text!r}: {exc}") from None
    return name, values


def with_effect(params: ContactParams, name: str, values: dict) -> ContactParams:
    cls = REGISTRY.get(name)
    full = {k: p.default for k, p in cls.parameters.items()}
    full.update(values)
    return params.with_values({f"effects.{name}.{k}": v for k, v in full.items()})


def load_effect_modules(paths) -> None:
    """Register the effects defined in user files (each a Python file with Effect subclasses)."""
    for path in paths or []:
        try:
            REGISTRY.load_module(path)
        except ValueError as exc:
            raise InputError(str(exc)) from None
