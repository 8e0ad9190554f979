"""Parameter files (the one reader of params JSON) and effect specifications, as every command takes them.

A params file is a calibration result (its ``params`` object is used) or a flat object of dotted keys.
``load_params`` gives the full ``ContactParams`` (compare, diagnose, the lab); ``load_steel`` the bean-steel values a
bean-bean calibration starts from; ``bean_bean_base`` turns those into the base parameters of its runs.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from beans import ContactPair, ContactParams
from beans.effects import REGISTRY
from calibration.data.keyvalue import parse_pairs
from calibration.data.limits import MAX_JSON_BYTES, MAX_JSON_DEPTH, MAX_NUMBER_DIGITS
from calibration.data.paper import paper_params
from calibration.errors import InputError
from rigs import RIGS

BEAN_STEEL_KEYS = tuple(k for k in ContactParams.keys() if k.startswith("bean_steel."))
# The bean-bean values a bean-bean calibration's runs start from before its design sets them (they never decide a
# result: every run of the calibration sets all three).
_BEAN_BEAN_START = ContactPair(0.5, 0.5, 0.05)


def read_params_json(path: str | Path, what: str = "params file") -> dict[str, float]:
    """The dotted-key numbers of a params JSON file (a result's ``params`` object, or the top level); InputError
    names ``what``, the file and the problem."""
    data = read_json(path, what)
    if isinstance(data, dict) and isinstance(data.get("params"), dict):
        data = data["params"]
    if not isinstance(data, dict):
        raise InputError(f"{what} {str(path)!r}: expected a JSON object of dotted keys")
    values = {}
    for key, value in data.items():
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise InputError(f"{what} {str(path)!r}: {key} = {value!r} is not a number")
        values[key] = float(value)
    return values


def read_json(path: str | Path, what: str):
    """A JSON file read whole and checked before it is used: UTF-8, at most MAX_JSON_BYTES, nested at most
    MAX_JSON_DEPTH deep, no key twice in an object, numbers of at most MAX_NUMBER_DIGITS digits and finite (JSON
    has no NaN or Infinity; Python's reader would take them)."""
    path = Path(path)
    where = f"{what} {str(path)!r}"
    if not path.is_file():
        raise InputError(f"{where}: " + ("is a folder; give the file in it" if path.is_dir() else "no such file"))
    if path.stat().st_size > MAX_JSON_BYTES:
        raise InputError(f"{where}: {path.stat().st_size} bytes, more than a params file needs (at most {MAX_JSON_BYTES})")
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{where}: not UTF-8 text ({exc.reason} at byte {exc.start}); save it as UTF-8") from None
    depth = _nesting(text)
    if depth > MAX_JSON_DEPTH:
        raise InputError(f"{where}: nested {depth} deep (at most {MAX_JSON_DEPTH})")

    def number(token: str):
        if len(token.lstrip("-").replace(".", "").split("e")[0].split("E")[0]) > MAX_NUMBER_DIGITS:
            raise InputError(f"{where}: the number {token[:20]}... has more than {MAX_NUMBER_DIGITS} digits")
        value = float(token)
        if not math.isfinite(value):
            raise InputError(f"{where}: the number {token} is beyond a double's range")
        return value

    def no_constant(token: str):
        raise InputError(f"{where}: {token} is not a number JSON allows (a measured value must be finite)")

    def unique(pairs):
        keys = [k for k, _ in pairs]
        twice = next((k for k in keys if keys.count(k) > 1), None)
        if twice is not None:
            raise InputError(f"{where}: key {twice!r} appears twice in one object; give it once")
        return dict(pairs)
    try:
        return json.loads(text, parse_int=number, parse_float=number, parse_constant=no_constant,
                          object_pairs_hook=unique)
    except json.JSONDecodeError as exc:
        raise InputError(f"{where}: not valid JSON ({exc})") from None


def _nesting(text: str) -> int:
    """The deepest nesting of objects and arrays in JSON text (brackets inside strings not counted)."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


FILLED = "the paper's calibrated value (the file does not set it)"


def params_source(path: str | Path, rigs) -> dict[str, str]:
    """{key: where its value comes from} for every contact key the ``rigs`` (names) depend on: the file, or
    FILLED. The one rule of every command that takes --params: a key the file lacks is filled from the paper's
    calibrated values, and the command says so first (its text's first line, ``params_source`` in its JSON)."""
    given = read_params_json(path)
    needed = [k for k in ContactParams.keys() if k.startswith("bean_steel.")
              or any(RIGS[r].bean_bean_contacts for r in rigs)]
    return {k: (f"the file {Path(path).name}" if k in given else FILLED) for k in needed}


def filled_sentence(source: dict[str, str]) -> str | None:
    """The line a command prints first when it filled keys (None when the file set every key it needs)."""
    filled = [k for k, v in source.items() if v == FILLED]
    if not filled:
        return None
    return (f"params: {len(filled)} of the {len(source)} contact keys these tests use are not in the file and take "
            f"the paper's calibrated values: {', '.join(filled)}")


def load_params(path: str | Path) -> ContactParams:
    """A params file over the paper's calibrated values for any key it does not give (``params_source`` says
    which)."""
    values = read_params_json(path)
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
    values = parse_pairs(rest, what=f"effect {name}", keys=cls.parameters, form="NAME:KEY=VALUE,...",
                         example=f"{name}:" + ",".join(f"{k}={p.default:g}" for k, p in cls.parameters.items()))
    try:
        cls(**values)  # bounds check, naming the key
    except ValueError as exc:
        raise InputError(f"effect {text!r}: {exc}") from None
    return name, values


def effect_values(name: str, values: dict) -> dict[str, float]:
    """Every parameter of effect ``name`` as dotted keys: ``values`` where given, the catalogue's defaults else."""
    cls = REGISTRY.get(name)
    return {f"effects.{name}.{k}": values.get(k, p.default) for k, p in cls.parameters.items()}


def with_effect(params: ContactParams, name: str, values: dict) -> ContactParams:
    """``params`` with effect ``name`` switched on (``effect_values``)."""
    return params.with_values(effect_values(name, values))


def load_effect_modules(paths) -> None:
    """Register the effects defined in user files (each a Python file with Effect subclasses)."""
    for path in paths or []:
        try:
            REGISTRY.load_module(path)
        except ValueError as exc:
            raise InputError(str(exc)) from None


def load_steel(path: str | Path | None, what: str = "--steel") -> dict[str, float]:
    """Bean-steel values (and effects) from a `calibrate steel` result or a flat JSON; the paper's when None."""
    if path is None:
        return {k: v for k, v in paper_params().as_dict().items() if k.startswith("bean_steel.")}
    values = read_params_json(path, what)
    if any(k not in values for k in BEAN_STEEL_KEYS):
        raise InputError(f"{what} {str(path)!r}: needs the keys {', '.join(BEAN_STEEL_KEYS)} (at top level or under "
                         "'params')")
    return {k: v for k, v in values.items() if k.startswith("bean_steel.") or k.startswith("effects.")}


def steel_values(steel) -> dict[str, float]:
    """Bean-steel values (and effects) as dotted keys, from a mapping or from ``ContactParams`` (its bean-bean
    values are left out: a bean-bean calibration sets them)."""
    if isinstance(steel, ContactParams):
        return {k: v for k, v in steel.as_dict().items() if k.startswith(("bean_steel.", "effects."))}
    return dict(steel)


def bean_bean_base(steel) -> ContactParams:
    """The base parameters of a bean-bean calibration's runs: the bean-steel values (and effects) given, as a
    mapping of dotted keys or as ``ContactParams``."""
    steel = steel_values(steel)
    missing = [k for k in BEAN_STEEL_KEYS if k not in steel]
    if missing:
        raise InputError(f"steel values: missing {', '.join(missing)}")
    steel_pair = ContactPair(*(float(steel[k]) for k in BEAN_STEEL_KEYS))
    return ContactParams(bean_bean=_BEAN_BEAN_START, bean_steel=steel_pair).with_values(
        {k: v for k, v in steel.items() if k.startswith("effects.")})
