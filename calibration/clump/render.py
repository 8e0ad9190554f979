"""Text rendering of the bean model report (``beancal bean``): the clump fit's quality and both masses."""
from __future__ import annotations


def format_bean_model(report: dict) -> str:
    """The clump fit's quality and both masses (``beancal bean``)."""
    b = report["bean"]
    out = []
    q, m = report["clump_fit"], report["mass"]
    out.append(f"{q['n_spheres']}-sphere clump for a {b['length_mm']} x {b['width_mm']} x {b['thickness_mm']} mm bean")
    out.append(f"  volume error            {q['volume_error_pct']:+.2f} %  ({q['clump_volume_mm3']:.1f} vs "
               f"{q['mesh_volume_mm3']:.1f} mm^3)")
    out.append("  principal inertia errors " + ", ".join(f"{e:+.2f} %" for e in q["inertia_errors_pct"]))
    out.append(f"  max surface deviation   {q['max_surface_deviation_mm']:.3f} mm")
    out.append(f"  rolling radius R        {q['rolling_radius_mm']:.3f} mm (rolling friction length = mu_r * R)")
    out.append(f"  mass from density       {m['mass_from_density_g']:.4f} g "
               f"({m['density_vs_weighed_pct']:+.1f} % of the weighed mass)")
    out.append(f"  mass from 1000-seed wt  {m['mass_from_thousand_seed_weight_g']:.4f} g")
    out.append(f"  mass used               {m['mass_used_g']:.4f} g ({m['mass_used']})")
    if "figure" in report:
        out.append(f"  figure                  {report['figure']}")
    return "\n".join(out)
