"""A calibration's result file -> a CalibratedBean, with where every value came from.

It takes any file `beancal` writes with a parameter set in it: reproduce.json, steel-calibration.json,
bean-calibration.json (the paper's method or waves), or a params file (a flat object of dotted keys). A key the
file lacks takes the paper's calibrated value, as every command does (calibration.data.params.load_params), and
the provenance says so.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

from beans import BeanSpec, ContactPair, ContactParams, build_bean_model
from calibration.data.params import FILLED, load_params, read_json
from calibration.data.paper import paper_params
from calibration.errors import InputError
from calibration.use.bean import MATERIAL_NAME, CalibratedBean
from rigs.contract import package_version

PAIR_KEYS = ("restitution", "static_friction", "rolling_friction")


def _kind(data: dict) -> str:
    """Which command wrote the file (by the keys only that command writes)."""
    if "side_by_side" in data and "steel" in data:
        return "reproduce"
    if "steps" in data and "seed_stream" in data:
        return "calibrate steel"
    if "measured_deg" in data:
        return f"calibrate bean ({data.get('method', 'paper')} method)"
    return "params file"


def _sources(kind: str, data: dict, given: set[str]) -> dict[str, str]:
    """{key: where its value comes from} for the six contact keys."""
    stated = data.get("params_source") if isinstance(data.get("params_source"), dict) else {}
    out = {}
    for k in ContactParams.keys():
        if k in stated:                      # the result says it itself (reproduce.json)
            out[k] = str(stated[k])
        elif k not in given:
            out[k] = FILLED
        elif kind == "calibrate steel" and k.startswith("bean_steel."):
            out[k] = "calibrated (calibrate steel)"
        elif kind.startswith("calibrate bean") and k.startswith("bean_bean."):
            out[k] = f"calibrated ({kind})"
        elif kind.startswith("calibrate bean"):
            out[k] = "given to the bean-bean calibration (its --steel)"
        else:
            out[k] = "the file's value"
    return out


def parse_materials(materials: dict | None) -> dict[str, ContactPair]:
    """{name: ContactPair or {restitution, static_friction, rolling_friction}} -> {name: ContactPair}; InputError
    names the material and the key."""
    out = {}
    for name, pair in (materials or {}).items():
        if not isinstance(name, str) or not MATERIAL_NAME.match(name) or name in ("bean", "steel"):
            raise InputError(f"material {name!r}: a name of lower-case letters, digits and _ (starting with a letter, "
                             "at most 32), not bean or steel (the calibration's own)")
        if isinstance(pair, ContactPair):
            out[name] = pair
            continue
        missing = [k for k in PAIR_KEYS if k not in (pair or {})]
        unknown = [k for k in (pair or {}) if k not in PAIR_KEYS]
        if missing or unknown:
            raise InputError(f"material {name}: " + (f"missing {', '.join(missing)}" if missing else
                                                     f"unknown key {unknown[0]!r}") +
                             f"; give the bean-{name} pair's {', '.join(PAIR_KEYS)} (rolling friction dimensionless)")
        try:
            out[name] = ContactPair(**{k: float(pair[k]) for k in PAIR_KEYS})
        except (TypeError, ValueError) as exc:
            raise InputError(f"material {name}: {str(exc).replace('ContactPair.', f'bean_{name}.')}") from None
    return out


def calibrated_bean(source=None, *, materials: dict | None = None, bean: BeanSpec | None = None) -> CalibratedBean:
    """The calibrated bean of ``source`` (a result file's path; None: the paper's calibrated values) with the
    user's ``materials`` ({name: bean-material restitution, static_friction, rolling_friction}) beside the
    calibration's steel, on the paper's bean (or ``bean``).

    Raises InputError for a bad file or material, UnrepresentableContact (a ValueError) when Bullet cannot
    represent the pairs at once."""
    if source is None:
        params, data, kind, digest, given = paper_params(), {}, "the paper's calibrated values", None, set()
        where = "the paper's calibrated values (assets/paper.toml)"
    else:
        path = Path(source)
        data = read_json(path, "calibration file")
        if not isinstance(data, dict):
            raise InputError(f"calibration file {str(path)!r}: expected a JSON object")
        kind = _kind(data)
        params = load_params(path)
        given = set(data["params"] if isinstance(data.get("params"), dict) else data)
        digest, where = hashlib.sha256(path.read_bytes()).hexdigest(), str(path)
    if params.effects:
        raise InputError(f"calibration file {where!r}: sets effects ({', '.join(n for n, _ in params.effects)}); an "
                         "effect is code the rigs run each step, not a coefficient a user's world can take")
    sources = ({k: "the paper's calibrated value" for k in paper_params().as_dict()} if source is None
               else _sources(kind, data, given))
    declared = parse_materials(materials)
    for name in declared:
        for k in PAIR_KEYS:
            sources[f"bean_{name}.{k}"] = "declared by the user (not calibrated)"
    provenance = {"source": where, "sha256": digest, "written_by": kind, "calibration_version": data.get("version"),
                  "package_version": package_version(),
                  "seeds": {k: data[k] for k in ("seed_stream", "settings", "seed") if k in data},
                  "preset": data.get("preset"), "method": data.get("method"), "notes": list(data.get("notes", []) or []), "values": sources}
    spec = bean or BeanSpec()
    return CalibratedBean(build_bean_model(spec), params.bean_bean, {"steel": params.bean_steel, **declared},
                          provenance)
