"""The one way to build a rig from dotted keys, and the one parser of their values.

Parameter keys (``bean_steel.restitution``, ...) go to the run; every other key is a setup key of the rig
(``drop_height_mm``) or of its bean (``bean.n_spheres``). Defaults come from the embedded paper data. Every
error names the key, the value and what is allowed.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import fields, replace

from beans import BeanSpec, ContactParams, build_bean_model
from calibration.data.keyvalue import split_pair
from calibration.data.paper import paper_bean_spec, paper_params, paper_rig_setup
from rigs import RIGS, Rig

PARAM_HELP = {
    "restitution": "coefficient of restitution, dimensionless, (0, 1]",
    "static_friction": "static (Coulomb) friction coefficient, dimensionless, >= 0",
    "rolling_friction": "rolling friction coefficient, dimensionless (torque = mu_r * R * F_n), >= 0",
}
_TRUE, _FALSE = ("true", "1", "yes"), ("false", "0", "no")
_KIND_TEXT = {bool: "true or false (also 1/0, yes/no)", int: "an integer", float: "a number", str: "text"}


def rig_class(rig_name: str) -> type[Rig]:
    if rig_name not in RIGS:
        raise ValueError(f"unknown rig {rig_name!r}; allowed: {', '.join(sorted(RIGS))}")
    return RIGS[rig_name]


def _field_default(f: dataclasses.Field):
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()


def setup_kinds(rig_name: str) -> dict[str, type]:
    """Every setup key of a rig (its own and ``bean.*``) with the type of its value."""
    out = {f.name: type(_field_default(f)) for f in fields(rig_class(rig_name))
           if f.name != "bean" and not f.name.startswith("_")}
    out.update({f"bean.{f.name}": type(_field_default(f)) for f in fields(BeanSpec)})
    return out


def parse_value(key: str, raw: str, kind: type):
    """``raw`` (text from a command line or a CSV cell, or a Python value from a notebook) as a value of ``kind``;
    ValueError names the key."""
    text = raw.strip() if isinstance(raw, str) else str(raw)
    try:
        if kind in (int, float) and "_" in text:  # Python reads 0.4_5 as 0.45; a bench value never has one
            raise ValueError
        if kind is bool:
            if text.lower() not in _TRUE + _FALSE:
                raise ValueError
            return text.lower() in _TRUE
        if kind is int:
            return int(text)
        if kind is float:
            value = float(text)
            if not math.isfinite(value):
                raise ValueError
            return value
    except ValueError:
        raise ValueError(f"{key} = {raw!r}: must be {_KIND_TEXT[kind]}") from None
    return text


def parse_assignment(text: str) -> tuple[str, str]:
    """``--set KEY=VALUE`` -> (key, raw value); the value is parsed by the key's kind (``parse_value``)."""
    return split_pair(text, what="--set", example="bean_steel.restitution=0.445")


def key_help(rig_name: str) -> dict[str, str]:
    """Every key a rig accepts with its help text (units included)."""
    rig_cls = rig_class(rig_name)
    out = {}
    for key in ContactParams.keys():
        pair, name = key.split(".")
        out[key] = f"{pair.replace('_', '-')} {PARAM_HELP[name]}"
    for f in fields(rig_cls):
        if f.name != "bean":
            out[f.name] = f.metadata.get("help", "")
    for f in fields(BeanSpec):
        out[f"bean.{f.name}"] = f.metadata.get("help", "")
    return out


def build_rig(rig_name: str, setup: dict | None = None, *, bean: BeanSpec | None = None,
              overrides: dict | None = None) -> Rig:
    """A rig with the paper's bench setup, then ``overrides`` (typed values, applied only where the rig has the
    key: one ``--set time_step_s=...`` serves every rig), then ``setup`` (typed values; an unknown key raises).
    ``bean.*`` keys change ``bean`` (default: the paper's bean)."""
    kinds = setup_kinds(rig_name)
    values = dict(paper_rig_setup(rig_name))
    values.update({k: v for k, v in (overrides or {}).items() if k in kinds})
    for key, value in (setup or {}).items():
        if key not in kinds:
            raise ValueError(f"unknown key {key!r} for rig {rig_name!r}; allowed: {', '.join(kinds)}")
        values[key] = value
    bean_values = {k[5:]: v for k, v in values.items() if k.startswith("bean.")}
    rig_values = {k: v for k, v in values.items() if not k.startswith("bean.")}
    rig = rig_class(rig_name)(bean=replace(bean or paper_bean_spec(), **bean_values), **rig_values)
    _check_clump(rig.bean)
    return rig


def _check_clump(spec: BeanSpec) -> None:
    """ValueError naming the bean when the clump fit cannot represent it (found now, not in the first run: the fit
    is memoised per bean, so a rig built again costs nothing)."""
    try:
        build_bean_model(spec)
    except ValueError as exc:
        raise ValueError(f"bean {spec.length_mm:g} x {spec.width_mm:g} x {spec.thickness_mm:g} mm with "
                         f"{spec.n_spheres} spheres cannot be built: {exc}") from None


def rig_from_setup(rig_name: str, setup: dict) -> Rig:
    """Rebuild a rig from its plain setup exactly (as ``rig.setup()`` gives it; no defaults applied)."""
    kwargs = dict(setup)
    bean = BeanSpec(**kwargs.pop("bean")) if "bean" in kwargs else BeanSpec()
    return rig_class(rig_name)(bean=bean, **kwargs)


def build(rig_name: str, assignments: dict) -> tuple[Rig, ContactParams]:
    """(rig, params) for ``rig_name``: the paper's defaults overridden by ``assignments`` (raw text values as --set
    gives them, or Python values).

    Raises ValueError naming the key for an unknown key, an unparsable value or a value out of range.
    """
    kinds = setup_kinds(rig_name)
    param_values, setup = {}, {}
    for key, raw in assignments.items():
        if key in ContactParams.keys():
            param_values[key] = parse_value(key, raw, float)
        elif key in kinds:
            setup[key] = parse_value(key, raw, kinds[key])
        else:
            raise ValueError(f"unknown key {key!r} for rig {rig_name!r}; allowed: {', '.join(key_help(rig_name))}")
    params = paper_params().with_values(param_values)
    return build_rig(rig_name, setup), params


def parse_setup_overrides(assignments: list[str]) -> dict:
    """``--set KEY=VALUE`` texts as typed setup values for every rig that has the key (compare, diagnose, the lab)."""
    out = {}
    for text in assignments:
        key, raw = parse_assignment(text)
        kinds = [setup_kinds(r)[key] for r in sorted(RIGS) if key in setup_kinds(r)]
        if not kinds:
            raise ValueError(f"--set {key!r}: not a setup key of any rig")
        out[key] = parse_value(key, raw, kinds[0])
    return out
