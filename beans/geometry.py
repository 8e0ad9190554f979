"""Bean geometry: measured dimensions and closed triangle meshes (millimetres throughout)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from beans._validate import positive


SEED_SIZE_MM = (0.5, 60.0)   # bounds on each axis of a seed, mm
MAX_ASPECT = 20              # longest over shortest axis


@dataclass(frozen=True)
class BeanDimensions:
    """The three axes a caliper measures, in mm: length L >= width W >= thickness T."""

    length_mm: float
    width_mm: float
    thickness_mm: float

    def __post_init__(self):
        # What a seed can be: from poppy (~1 mm) to the largest beans (~40 mm), with room either side; no thinner
        # than 1/20 of its length (a needle or a flake is not a clump of spheres in a row).
        for name in ("length_mm", "width_mm", "thickness_mm"):
            positive("BeanDimensions", name, getattr(self, name))
            v = getattr(self, name)
            if not SEED_SIZE_MM[0] <= v <= SEED_SIZE_MM[1]:
                raise ValueError(f"bean.{name} = {v!r}: must lie in [{SEED_SIZE_MM[0]}, {SEED_SIZE_MM[1]}] mm "
                                 "(the size of a seed)")
        if self.thickness_mm * MAX_ASPECT < self.length_mm:
            raise ValueError(f"bean.thickness_mm = {self.thickness_mm!r}: must be at least 1/{MAX_ASPECT} of "
                             f"bean.length_mm = {self.length_mm!r} (a clump in a row cannot model a flake)")
        if not (self.length_mm >= self.width_mm >= self.thickness_mm):
            raise ValueError(
                f"BeanDimensions: need length_mm >= width_mm >= thickness_mm, got "
                f"{self.length_mm} / {self.width_mm} / {self.thickness_mm}")

    @property
    def equivalent_diameter_mm(self) -> float:
        """Eq. (1) of the paper: the geometric mean of L, W and T."""
        return (self.length_mm * self.width_mm * self.thickness_mm) ** (1.0 / 3.0)

    @property
    def sphericity(self) -> float:
        """Eq. (2) of the paper: equivalent diameter over length (a fraction, not %)."""
        return self.equivalent_diameter_mm / self.length_mm

    @property
    def ellipsoid_volume_mm3(self) -> float:
        return math.pi / 6.0 * self.length_mm * self.width_mm * self.thickness_mm


def ellipsoid_mesh(dims: BeanDimensions, subdivisions: int = 4) -> trimesh.Trimesh:
    """A watertight ellipsoid with the bean's axes: length along x, width along y, thickness along z.

    Parameters
    ----------
    dims : BeanDimensions
    subdivisions : int
        Icosphere subdivision level; 4 gives 5120 faces, whose volume is 0.3 % below the exact ellipsoid.

    Returns
    -------
    trimesh.Trimesh, vertices in mm, centred at the origin.
    """
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    scale = np.array([dims.length_mm, dims.width_mm, dims.thickness_mm]) / 2.0
    return trimesh.Trimesh(vertices=sphere.vertices * scale, faces=sphere.faces, process=True)


def load_mesh(path: str | Path, *, units_per_mm: float = 1.0) -> trimesh.Trimesh:
    """Load a user's bean mesh (STL, OBJ, PLY, ... anything trimesh reads), returned in mm.

    Parameters
    ----------
    path : path of the mesh file
    units_per_mm : how many file units make one millimetre (1 for a file in mm, 0.001 for a file in m).

    Raises
    ------
    ValueError
        If the file does not exist, cannot be read as a single mesh, or the mesh is not watertight
        (a clump fit needs a closed surface to know what is inside).
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"mesh file {str(path)!r}: no such file")
    positive("load_mesh", "units_per_mm", units_per_mm)
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as exc:  # trimesh raises many kinds; the user needs the file name and the cause
        raise ValueError(f"mesh file {str(path)!r}: cannot be read as a mesh ({exc})") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError(f"mesh file {str(path)!r}: holds no triangle mesh")
    if not mesh.is_watertight:
        raise ValueError(
            f"mesh file {str(path)!r}: the mesh is not watertight ({len(mesh.faces)} faces); "
            "close its holes (e.g. trimesh.repair.fill_holes or a mesh editor) before fitting spheres")
    mesh = mesh.copy()
    mesh.apply_scale(1.0 / units_per_mm)
    if mesh.volume < 0:
        mesh.invert()
    return mesh
