"""Small validators shared by the frozen dataclasses: each error names the field, the value and what is allowed."""
import math


def positive(owner: str, field: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{owner}.{field} = {value!r}: must be a finite number > 0")


def non_negative(owner: str, field: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{owner}.{field} = {value!r}: must be a finite number >= 0")


def in_range(owner: str, field: str, value: float, lo: float, hi: float, *, lo_open=False, hi_open=False) -> None:
    ok = isinstance(value, (int, float)) and math.isfinite(value)
    if ok:
        ok = (value > lo if lo_open else value >= lo) and (value < hi if hi_open else value <= hi)
    if not ok:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ValueError(f"{owner}.{field} = {value!r}: must lie in {left}{lo}, {hi}{right}")
