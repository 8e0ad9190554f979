"""The one JSON encoding of results.

NumPy scalars and arrays become numbers and lists. A value that is not a number (NaN, infinity: the confidence
interval of a single replicate, the mean of runs that all failed) becomes null, because NaN is not JSON and a
reader would reject the whole file; the result says next to such a value why it is missing. Anything else that
JSON cannot hold is an error (a result that silently became a string would not read back as what it was).
"""
from __future__ import annotations

import json
import math

import numpy as np


def _plain(o):
    if isinstance(o, dict):
        return {k: _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, np.ndarray):
        return _plain(o.tolist())
    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def _refuse(o):
    raise TypeError(f"not JSON serialisable: {type(o).__name__} {o!r}")


def dumps(obj) -> str:
    """Indented, strictly valid JSON text of a result."""
    return json.dumps(_plain(obj), indent=2, allow_nan=False, default=_refuse)


def write_json(path, obj) -> None:
    """A result as JSON at ``path``, whole or not at all (temporary file, then rename)."""
    from beans.atomic import write_atomically
    write_atomically(path, dumps(obj))
