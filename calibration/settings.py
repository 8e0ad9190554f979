"""Build a rig and its parameters from dotted ``KEY=VALUE`` settings.

Parameter keys (``bean_steel.restitution``, ...) go to the run; every other key is a setup key of the rig
(``drop_height_mm``) or of its bean (``bean.n_spheres``). Every error names the key, the value and what is
allowed.
"""
from __future__ import annotations

import dataclasses
from dataclasses import fields, replace

from beans import BeanSpec, ContactParams
from calibration.paper import paper_bean_spec, paper_params, paper_rig_setup
from rigs import RIGS

PARAM_HELP = {
    "restitution": "coefficient of restitution, dimensionless, (0, 1]",
    "static_friction": "static (Coulomb) friction coefficient, dimensionless, >= 0",
    "rolling_friction": "rolling friction coefficient, dimensionless (torque = mu_r * R * F_n), >= 0",
}


def key_help(rig_name: str) -> dict[str, str]:
    """Every key a rig accepts with its help text (units included)."""
    rig_cls = _rig_class(rig_name)
    out = {}
    for key in ContactParams.keys():
        pair, name = key.split(".")
        out[key] = f"{pair.replace('_', '-')} {PARAM_HELP[name]}"
    for f in fields(rig_cls):
        if f.name == "bean":
            continue
        out[f.name] = f.metadata.get("help", "")
    for f in fields(BeanSpec):
        out[f"bean.{f.name}"] = f.metadata.get("help", "")
    return out


def _rig_class(rig_name: str):
    if rig_name not in RIGS:
        raise ValueError(f"unknown rig {rig_name!r}; allowed: {', '.join(sorted(RIGS))}")
    return RIGS[rig_name]


def parse_assignment(text: str) -> tuple[str, str]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip() or not value.strip():
        raise ValueError(f"--set {text!r}: expected KEY=VALUE, e.g. bean_steel.restitution=0.445")
    return key.strip(), value.strip()


def _convert(key: str, raw: str, example):
    try:
        if isinstance(example, bool):
            low = raw.lower()
            if low not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError
            return low in ("true", "1", "yes")
        if isinstance(example, int):
            return int(raw)
        if isinstance(example, float):
            return float(raw)
    except ValueError:
        kind = {bool: "true or false", int: "an integer", float: "a number"}[type(example)]
        raise ValueError(f"{key} = {raw!r}: must be {kind}") from None
    return raw


def build(rig_name: str, assignments: dict[str, str]):
    """(rig, params) for ``rig_name`` with the paper's defaults overridden by ``assignments``.

    Raises ValueError naming the key for an unknown key, an unparsable value or a value out of range.
    """
    rig_cls = _rig_class(rig_name)
    params = paper_params()
    param_values, setup_values, bean_values = {}, dict(paper_rig_setup(rig_name)), {}
    bean = paper_bean_spec()
    setup_fields = {f.name: f for f in fields(rig_cls) if f.name != "bean"}
    bean_fields = {f.name: f for f in fields(BeanSpec)}
    for key, raw in assignments.items():
        if key in ContactParams.keys():
            param_values[key] = _convert(key, raw, 0.0)
        elif key in setup_fields:
            setup_values[key] = _convert(key, raw, _default(rig_cls, setup_fields[key]))
        elif key.startswith("bean.") and key[5:] in bean_fields:
            bean_values[key[5:]] = _convert(key, raw, getattr(bean, key[5:]))
        else:
            allowed = ", ".join(key_help(rig_name))
            raise ValueError(f"unknown key {key!r} for rig {rig_name!r}; allowed: {allowed}")
    params = params.with_values(param_values)
    try:
        bean = replace(bean, **bean_values)
    except ValueError as exc:
        raise ValueError(str(exc)) from None
    rig = rig_cls(bean=bean, **setup_values)
    return rig, params


def _default(cls, f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    return f.default_factory()
