"""The paper's data (assets/paper.toml), installed as the package ``beancal_assets``."""
from __future__ import annotations

import csv
import functools
import tomllib
from importlib import resources

import numpy as np

from beans import BeanSpec, ContactPair, ContactParams


@functools.lru_cache(maxsize=1)
def paper_data() -> dict:
    """The parsed TOML (read once; treat as read-only)."""
    text = resources.files("beancal_assets").joinpath("paper.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def paper_bean_spec() -> BeanSpec:
    d = paper_data()["bean"]
    return BeanSpec(length_mm=d["size"]["length_mm"], width_mm=d["size"]["width_mm"],
                    thickness_mm=d["size"]["thickness_mm"], density_kg_m3=d["mass"]["density_kg_m3"],
                    thousand_seed_weight_g=d["mass"]["thousand_seed_weight_g"])


def paper_params() -> ContactParams:
    """The paper's calibrated values: the default parameters of a single run (never a fit's starting data)."""
    ref = paper_data()["reference"]
    bs = ref["bean_steel"]
    bb = ref["bean_bean"]
    return ContactParams(
        bean_bean=ContactPair(bb["restitution"], bb["static_friction"], bb["rolling_friction"]),
        bean_steel=ContactPair(bs["restitution"]["value"], bs["static_friction"]["value"],
                               bs["rolling_friction"]["value"]),
    )


def paper_rig_setup(rig_name: str) -> dict:
    """Setup keys of a rig taken from the paper's bench description."""
    bench = paper_data()["bench"]
    if rig_name == "drop":
        return {"drop_height_mm": bench["drop"]["drop_height_mm"]}
    if rig_name == "roll":
        return {"incline_deg": bench["roll"]["incline_deg"], "release_mm": bench["roll"]["release_mm"]}
    if rig_name == "repose":
        r = bench["repose"]
        return {"n_seeds": r["n_seeds"], "cylinder_diameter_mm": r["cylinder_diameter_mm"],
                "cylinder_height_mm": r["cylinder_height_mm"], "lift_speed_mm_s": r["lift_speed_mm_s"]}
    return {}


def paper_measurement(rig_name: str) -> dict[str, float]:
    """The paper's measured bench means, keyed by the rig's observable names."""
    bench = paper_data()["bench"]
    if rig_name == "drop":
        return {"rebound_mm": bench["drop"]["rebound_mm"]}
    return {}


def paper_table(name: str, columns) -> np.ndarray:
    """Numeric columns of one of the paper's tables (assets/*.csv; lines starting with # are comments)."""
    text = resources.files("beancal_assets").joinpath(name).read_text(encoding="utf-8")
    rows = [r for r in csv.DictReader(line for line in text.splitlines() if not line.startswith("#"))]
    return np.array([[float(r[c]) for c in columns] for r in rows])


def paper_table2() -> list[dict]:
    """Table 2, the paper's steepest ascent: step, angle (deg) and delta (%) per step."""
    t = paper_table("table2_steepest_ascent.csv", ["run", "A", "B", "C", "angle_deg", "delta_pct"])
    return [{"step": int(r[0]), "angle_deg": r[4], "delta_pct": r[5]} for r in t]
