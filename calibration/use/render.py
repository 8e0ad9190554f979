"""The calibrated bean in words: what `beancal export` prints (units in every line)."""
from __future__ import annotations

from calibration.use.bean import CalibratedBean, bean_volume_m3
from calibration.use.export import TRANSFERS


def format_bean(bean: CalibratedBean, paths=()) -> str:
    m, p = bean.model, bean.provenance
    lines = [f"calibrated bean from {p.get('source')} (written by {p.get('written_by')}, beancal "
             f"{p.get('calibration_version') or '?'}; exported by beancal {p.get('package_version')})"]
    if p.get("preset") == "smoke" and p.get("method") != "check":   # reproduce's check runs no preset
        lines.append("WARNING: the file comes from the smoke preset: a check of the pipeline, not a calibration")
    lines.append(f"bean: {len(m.radii_m)} spheres, mass {m.mass_kg * 1e3:.4f} g, volume {bean_volume_m3(m) * 1e9:.2f} mm^3, "
                 f"principal inertia {', '.join(f'{v:.4g}' for v in m.inertia_kg_m2)} kg m^2, rolling radius "
                 f"{m.rolling_radius_m * 1e3:.3f} mm")
    lines.append("pairs (restitution, static friction, rolling friction dimensionless) and where each comes from:")
    for name, pair in (("bean_bean", bean.bean_bean), *((f"bean_{k}", v) for k, v in bean.pairs.items())):
        srcs = {p["values"].get(f"{name}.{k}", "?") for k in ("restitution", "static_friction", "rolling_friction")}
        lines.append(f"  {name}: {pair.restitution:.4g}, {pair.static_friction:.4g}, {pair.rolling_friction:.4g}  "
                     f"({'; '.join(sorted(srcs))})")
    lines.append("PyBullet per-body values (lateral friction, restitution, rolling friction m):")
    for name in ("bean", *bean.materials):
        v = bean.body_values(name)
        lines.append(f"  {name}: {v.friction:.5g}, {v.restitution:.5g}, {v.rolling_friction_m:.5g}")
    s = bean.settings
    lines.append(f"engine settings the values go with: time step {s.time_step_s:g} s, {s.solver_iterations} solver "
                 f"iterations, contact ERP {s.contact_erp:g}")
    lines.append(TRANSFERS)
    if paths:
        lines.append("wrote: " + ", ".join(str(x) for x in paths))
    return "\n".join(lines)
