"""Fit a clump of N overlapping spheres to a closed bean mesh (millimetres throughout).

The clump is a row of spheres whose centres lie on the mesh's long principal axis. That choice is physics,
not convenience: a clump's cross-section decides how it rolls (docs/paper-notes.md, roll probe: two spheres side by
side rolled only 15-150 mm where a single row with a round cross-section rolled the bench's 237 mm), and for
collinear centres the union of the spheres is a body of revolution whose volume and inertia can be integrated
exactly along the axis, so overlaps are never counted twice. The price is that the bean's elliptical
cross-section (6.07 x 5.39 mm for the paper's bean) becomes round; the fit reports that as its largest surface
deviation.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh
from scipy import optimize
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class SphereClump:
    """Spheres in the bean's principal frame (origin at the centre of mass, x the long axis), in mm."""

    centres_mm: tuple[tuple[float, float, float], ...]
    radii_mm: tuple[float, ...]

    def __post_init__(self):
        c = np.asarray(self.centres_mm, dtype=float)
        r = np.asarray(self.radii_mm, dtype=float)
        if c.ndim != 2 or c.shape[1] != 3 or len(c) == 0:
            raise ValueError(f"SphereClump.centres_mm: need shape (N, 3) with N >= 1, got {c.shape}")
        if r.shape != (len(c),):
            raise ValueError(f"SphereClump.radii_mm: need shape ({len(c)},), got {r.shape}")
        if not np.all(np.isfinite(c)) or not np.all(np.isfinite(r)) or np.any(r <= 0):
            raise ValueError("SphereClump: centres must be finite and radii finite and > 0")

    @property
    def centres(self) -> np.ndarray:
        """(N, 3) array of sphere centres, mm."""
        return np.asarray(self.centres_mm, dtype=float)

    @property
    def radii(self) -> np.ndarray:
        """(N,) array of sphere radii, mm."""
        return np.asarray(self.radii_mm, dtype=float)

    @property
    def n_spheres(self) -> int:
        return len(self.radii_mm)


CHECK_CELLS_PER_EXTENT = 200  # voxels along the clump's longest extent, at least (0.05 mm for a 10 mm bean)


def union_mass_properties(centres: np.ndarray, radii: np.ndarray, spacing_mm: float | None = None):
    """Volume, centroid and inertia tensor of the union of spheres, each point of space counted once.

    Midpoint voxel integration on a regular grid; the error falls as spacing**2 (0.05 mm on a 10 mm bean:
    below 0.1 % in volume and inertia). It works for any sphere layout, so it checks the exact axial
    integration used by the fit.

    Parameters
    ----------
    centres : (N, 3) array, mm
    radii : (N,) array, mm
    spacing_mm : grid spacing, mm; default 0.05 mm, coarser for clumps over 10 mm long so that the grid has
        ``CHECK_CELLS_PER_EXTENT`` cells along the longest extent whatever the size (the relative error, which
        goes as (spacing / size)**2, stays that of a 10 mm bean; the cost stays a 10 mm bean's)

    Returns
    -------
    volume_mm3 : float
    centroid_mm : (3,) array
    inertia_mm5 : (3, 3) array, the inertia tensor about the centroid per unit density (mm^5).
    """
    centres = np.asarray(centres, float)
    radii = np.asarray(radii, float)
    if centres.ndim != 2 or centres.shape[1] != 3 or radii.shape != (len(centres),):
        raise ValueError(f"union_mass_properties: need centres (N, 3) and radii (N,), got {centres.shape}, {radii.shape}")
    lo = (centres - radii[:, None]).min(axis=0)
    hi = (centres + radii[:, None]).max(axis=0)
    if spacing_mm is None:
        spacing_mm = max(0.05, float((hi - lo).max()) / CHECK_CELLS_PER_EXTENT)
    axes = [np.arange(lo[k] + spacing_mm / 2, hi[k], spacing_mm) for k in range(3)]
    dv = spacing_mm ** 3
    yy, zz = np.meshgrid(axes[1], axes[2], indexing="ij")
    yz = np.stack([yy.ravel(), zz.ravel()], axis=1)
    s0 = 0.0
    s1 = np.zeros(3)
    s2 = np.zeros((3, 3))
    r2 = radii ** 2
    for x in axes[0]:  # one slab at a time keeps memory small
        pts = np.column_stack([np.full(len(yz), x), yz])
        inside = np.zeros(len(pts), bool)
        for c, rr in zip(centres, r2):
            if abs(x - c[0]) > np.sqrt(rr):
                continue
            inside |= ((pts - c) ** 2).sum(axis=1) <= rr
        p = pts[inside]
        if len(p) == 0:
            continue
        s0 += len(p)
        s1 += p.sum(axis=0)
        s2 += p.T @ p
    volume = s0 * dv
    centroid = s1 * dv / volume
    second = s2 * dv - volume * np.outer(centroid, centroid)  # second moments about the centroid
    inertia = np.trace(second) * np.eye(3) - second
    return volume, centroid, inertia


def _principal_frame(mesh: trimesh.Trimesh):
    """Centroid and rotation (columns = principal axes, the first the long axis, right-handed)."""
    centroid = np.asarray(mesh.center_mass)
    moments, axes = np.linalg.eigh(np.asarray(mesh.moment_inertia))  # ascending: smallest moment = long axis
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    return centroid, axes, moments


def _section_radius_profile(mesh: trimesh.Trimesh, xs: np.ndarray) -> np.ndarray:
    """Equal-area radius sqrt(A(x)/pi) of the mesh's cross-sections normal to x, mm."""
    areas = np.zeros(len(xs))
    for i, x in enumerate(xs):
        sec = mesh.section(plane_origin=[x, 0, 0], plane_normal=[1, 0, 0])
        if sec is None:
            continue
        planar, _ = sec.to_2D()
        areas[i] = sum(poly.area for poly in planar.polygons_full)
    return np.sqrt(areas / np.pi)


def _axial_union(xc: np.ndarray, r: np.ndarray, xs: np.ndarray):
    """Exact radius profile, volume and inertia (per unit density) of collinear spheres on the x axis.

    Collinear spheres cut every plane x = const in concentric discs, so the union's section is the largest
    disc: overlaps are counted once by construction.
    """
    h2 = r[None, :] ** 2 - (xs[:, None] - xc[None, :]) ** 2
    rho2 = np.clip(h2, 0, None).max(axis=1)
    dx = xs[1] - xs[0]
    area = np.pi * rho2
    volume = area.sum() * dx
    x_com = (area * xs).sum() * dx / volume
    i_axial = (np.pi * rho2 ** 2 / 2).sum() * dx
    i_trans = (np.pi * rho2 ** 2 / 4 + area * (xs - x_com) ** 2).sum() * dx
    return np.sqrt(rho2), volume, x_com, np.array([i_axial, i_trans, i_trans])


@dataclass(frozen=True)
class ClumpFit:
    """A fitted clump and how well it matches the mesh (all in the mesh's principal frame)."""

    clump: SphereClump
    mesh_volume_mm3: float
    clump_volume_mm3: float
    mesh_principal_inertia_mm5: tuple[float, float, float]
    clump_principal_inertia_mm5: tuple[float, float, float]
    max_surface_deviation_mm: float
    rolling_radius_mm: float = field(default=0.0)

    @property
    def volume_error_pct(self) -> float:
        return 100.0 * (self.clump_volume_mm3 - self.mesh_volume_mm3) / self.mesh_volume_mm3

    @property
    def inertia_errors_pct(self) -> tuple[float, float, float]:
        m = np.asarray(self.mesh_principal_inertia_mm5)
        c = np.asarray(self.clump_principal_inertia_mm5)
        return tuple(float(v) for v in 100.0 * (c - m) / m)

    def quality(self) -> dict:
        """The fit's quality as plain numbers (for reports and JSON)."""
        return {
            "n_spheres": self.clump.n_spheres,
            "volume_error_pct": round(self.volume_error_pct, 3),
            "inertia_errors_pct": [round(v, 3) for v in self.inertia_errors_pct],
            "max_surface_deviation_mm": round(self.max_surface_deviation_mm, 4),
            "mesh_volume_mm3": round(self.mesh_volume_mm3, 3),
            "clump_volume_mm3": round(self.clump_volume_mm3, 3),
            "rolling_radius_mm": round(self.rolling_radius_mm, 4),
        }


def fit_clump(mesh: trimesh.Trimesh, n_spheres: int = 12, *, grid_spacing_mm: float | None = None) -> ClumpFit:
    """Fit ``n_spheres`` collinear spheres to a closed mesh (mm).

    The centres lie on the long principal axis inside the mesh; centres and radii minimise the squared
    relative errors of volume and of the three principal moments of inertia, plus the mismatch between the
    union's radius profile and the mesh's equal-area section radius. The quality is then measured
    independently: volume and inertia by voxel integration of the union, surface deviation both ways
    (mesh surface to clump surface and back).

    Parameters
    ----------
    mesh : watertight trimesh.Trimesh in mm (any position and orientation).
    n_spheres : int, >= 1.
    grid_spacing_mm : voxel spacing of the independent quality check (default: union_mass_properties').
    """
    if not isinstance(n_spheres, int) or n_spheres < 1 or n_spheres > 64:
        raise ValueError(f"fit_clump: n_spheres = {n_spheres!r}: must be an integer in [1, 64]")
    if not mesh.is_watertight:
        raise ValueError("fit_clump: the mesh is not watertight, so its volume and inside are undefined")
    centroid, axes, mesh_moments = _principal_frame(mesh)
    local = trimesh.Trimesh(vertices=(mesh.vertices - centroid) @ axes, faces=mesh.faces, process=False)
    xmin, xmax = local.vertices[:, 0].min(), local.vertices[:, 0].max()
    target_volume = float(local.volume)
    target_moments = np.asarray(mesh_moments, float)

    stations = np.linspace(xmin, xmax, 121)
    rho_target_coarse = _section_radius_profile(local, stations)
    xs = np.linspace(xmin - 0.05 * (xmax - xmin), xmax + 0.05 * (xmax - xmin), 1600)
    rho_target = np.interp(xs, stations, rho_target_coarse, left=0.0, right=0.0)
    rho_max = rho_target.max()

    n = n_spheres

    def unpack(z):
        return z[:n], z[n:]

    def loss(z):
        xc, r = unpack(z)
        rho, vol, x_com, moments = _axial_union(xc, r, xs)
        err_v = (vol - target_volume) / target_volume
        err_i = (moments - target_moments) / target_moments
        err_s = np.mean((rho - rho_target) ** 2) / rho_max ** 2
        return 4.0 * err_v ** 2 + np.sum(err_i ** 2) + 2.0 * err_s + 0.1 * (x_com / (xmax - xmin)) ** 2

    if n == 1:
        x0 = np.array([0.0])
    else:
        x0 = np.linspace(xmin, xmax, n + 2)[1:-1] * 0.9
    r0 = np.maximum(np.interp(x0, stations, rho_target_coarse), 0.1 * rho_max) * 1.05
    bounds = [(xmin, xmax)] * n + [(0.02 * rho_max, 1.5 * rho_max)] * n
    res = optimize.minimize(loss, np.concatenate([x0, r0]), method="L-BFGS-B", bounds=bounds,
                            options={"maxiter": 2000})
    xc, r = unpack(res.x)
    order = np.argsort(xc)
    xc, r = xc[order], r[order]
    # Re-centre so the clump's own centre of mass is the origin of the body frame.
    _, _, x_com, _ = _axial_union(xc, r, xs)
    xc = xc - x_com
    centres = np.column_stack([xc, np.zeros(n), np.zeros(n)])
    inside = local.contains(centres + np.array([x_com, 0, 0]))
    if not np.all(inside):
        raise ValueError(f"fit_clump: {int((~inside).sum())} sphere centres fell outside the mesh; "
                         "the long-axis row does not suit this shape (try fewer spheres)")
    clump = SphereClump(centres_mm=tuple(map(tuple, centres.tolist())), radii_mm=tuple(r.tolist()))
    return _checked_fit(clump, local, x_com, xs, target_volume, target_moments, grid_spacing_mm)


def _checked_fit(clump: SphereClump, local, x_com: float, xs, target_volume: float, target_moments,
                 grid_spacing_mm: float | None) -> ClumpFit:
    """The fit with its quality measured independently of the loss it minimised: volume and inertia by voxel
    integration of the union, surface deviation both ways, the rolling radius at the centre of mass."""
    vol, cen, inertia = union_mass_properties(clump.centres, clump.radii, grid_spacing_mm)
    clump_moments = np.sort(np.linalg.eigvalsh(inertia))
    shifted_local = local.copy()
    shifted_local.apply_translation([-x_com, 0, 0])
    deviation = _surface_deviation(shifted_local, clump)
    rolling_radius = float(np.sqrt(np.interp(0.0, xs - x_com, _axial_union(clump.centres[:, 0], clump.radii, xs - x_com)[0] ** 2)))
    if not rolling_radius > 0:
        raise ValueError(f"fit_clump: the clump of {len(clump.radii_mm)} spheres has no cross-section at its centre of "
                         "mass (a gap between spheres there): the bean is too slender for that many spheres in a row "
                         "(try fewer spheres, or a thicker bean)")
    return ClumpFit(
        clump=clump,
        mesh_volume_mm3=target_volume,
        clump_volume_mm3=float(vol),
        mesh_principal_inertia_mm5=tuple(float(v) for v in target_moments),
        clump_principal_inertia_mm5=tuple(float(v) for v in clump_moments),
        max_surface_deviation_mm=deviation,
        rolling_radius_mm=rolling_radius,
    )


def _union_surface_samples(clump: SphereClump, per_sphere: int = 3000, seed: int = 0) -> np.ndarray:
    """Points on the union's outer surface: sphere surface points not inside another sphere."""
    rng = np.random.default_rng(seed)
    c, r = clump.centres, clump.radii
    pts = []
    for i in range(len(r)):
        d = rng.normal(size=(per_sphere, 3))
        p = c[i] + r[i] * d / np.linalg.norm(d, axis=1, keepdims=True)
        dist = np.linalg.norm(p[:, None, :] - c[None, :, :], axis=2) - r[None, :]
        dist[:, i] = np.inf
        pts.append(p[dist.min(axis=1) > -1e-9])
    return np.concatenate(pts)


def _surface_deviation(mesh: trimesh.Trimesh, clump: SphereClump) -> float:
    """Largest distance between the two surfaces, taken both ways, mm (a symmetric Hausdorff distance).

    Mesh -> clump: outside the union the distance is exact (the smallest sphere SDF); inside, the nearest
    of dense union-surface samples. Clump -> mesh: trimesh's exact closest point on the mesh.
    """
    mesh_pts = np.asarray(mesh.vertices)
    union_pts = _union_surface_samples(clump)
    sdf = (np.linalg.norm(mesh_pts[:, None, :] - clump.centres[None], axis=2) - clump.radii[None]).min(axis=1)
    tree_dist, _ = cKDTree(union_pts).query(mesh_pts)
    mesh_to_clump = np.where(sdf > 0, sdf, tree_dist)
    sub = union_pts[:: max(1, len(union_pts) // 4000)]
    _, clump_to_mesh, _ = trimesh.proximity.closest_point(mesh, sub)
    return float(max(mesh_to_clump.max(), np.max(clump_to_mesh)))
