"""The one JSON encoding of results: NumPy scalars and arrays become numbers and lists; anything else that JSON
cannot hold is an error (a result that silently became a string would not read back as what it was)."""
from __future__ import annotations

import json

import numpy as np


def _default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__} {o!r}")


def dumps(obj) -> str:
    """Indented JSON text of a result."""
    return json.dumps(obj, indent=2, default=_default)
