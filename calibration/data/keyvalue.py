"""The one parser of ``KEY=VALUE`` lists, for every option and argument that takes one (``--set``, ``--vary``,
``--effect NAME:KEY=VALUE,...``, ``--noise``, ``--runs-per-point``), with one error shape:

    {what} {item!r}: {problem}; expected {form}, e.g. {example}

where ``what`` is the option as the user typed it, ``item`` the one entry at fault, ``problem`` what is wrong with
it (no ``=``, an unknown key and the ones allowed, a value that is not what the key takes). InputError, so the
command exits 2 with it."""
from __future__ import annotations

from collections.abc import Callable, Iterable

from calibration.errors import InputError


def _fail(what: str, item: str, problem: str, form: str, example: str):
    raise InputError(f"{what} {item!r}: {problem}; expected {form}, e.g. {example}")


def split_pair(item: str, *, what: str, form: str = "KEY=VALUE", example: str) -> tuple[str, str]:
    """``KEY=VALUE`` -> (key, raw value), both stripped and non-empty."""
    key, sep, value = item.partition("=")
    if not sep or not key.strip() or not value.strip():
        _fail(what, item, "no KEY=VALUE" if not sep else "an empty key or value", form, example)
    return key.strip(), value.strip()


def parse_pairs(items: str | Iterable[str] | None, *, what: str, example: str,
                keys: Iterable[str] | None = None, value: Callable[[str], object] = float,
                value_text: str = "a number", form: str = "KEY=VALUE") -> dict:
    """``KEY=VALUE,KEY=VALUE`` (one string, comma-separated) or a list of ``KEY=VALUE`` (a repeatable option) ->
    {key: value(raw)}. ``keys``: the keys allowed (None: any); ``value``: the raw value's converter, raising
    ValueError (or InputError with its own words) when the value is not what the key takes (``value_text``)."""
    if items is None:
        return {}
    if isinstance(items, str):
        items = [s for s in (part.strip() for part in items.split(",")) if s]
    allowed = None if keys is None else list(keys)
    out = {}
    for item in items:
        key, raw = split_pair(item, what=what, form=form, example=example)
        if allowed is not None and key not in allowed:
            _fail(what, item, f"{key!r} is not one of {', '.join(allowed)}", form, example)
        try:
            out[key] = value(raw)
        except InputError:
            raise   # the converter's own words
        except ValueError:
            _fail(what, item, f"{key} = {raw!r} is not {value_text}", form, example)
    return out
