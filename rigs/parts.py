"""Static steel parts built from trimesh meshes, each checked against its expected bounding box.

A static compound of boxes made with createCollisionShapeArray once got a wrong AABB here (half a ring missing,
beans fell through; docs/paper-notes.md), so every part is one body and its AABB is compared with the mesh's bounds.
"""
from __future__ import annotations

import numpy as np
import trimesh


def _is_box(mesh: trimesh.Trimesh) -> bool:
    obb = mesh.bounding_box_oriented
    return len(mesh.vertices) == 8 and abs(mesh.volume - obb.volume) <= 1e-9 * max(obb.volume, 1e-30)


def create_static_part(client, mesh_m: trimesh.Trimesh, *, friction: float, restitution: float,
                       rolling_friction_m: float, position_m=(0.0, 0.0, 0.0),
                       orientation_xyzw=(0.0, 0.0, 0.0, 1.0), name: str = "part") -> int:
    """Create a static (mass 0) steel part from a mesh in metres and return its body id.

    A box mesh becomes Bullet's exact box primitive, another convex mesh a convex hull, anything else a
    concave triangle mesh (static only). The body's AABB must contain the mesh's transformed bounds and
    exceed them by no more than the collision margin plus Bullet's AABB padding; otherwise RuntimeError.
    """
    if not isinstance(mesh_m, trimesh.Trimesh) or len(mesh_m.faces) == 0:
        raise ValueError(f"{name}: need a non-empty trimesh.Trimesh")
    centre = mesh_m.bounding_box_oriented.primitive.transform[:3, 3] if _is_box(mesh_m) else np.zeros(3)
    if _is_box(mesh_m):
        obb = mesh_m.bounding_box_oriented
        half = np.asarray(obb.primitive.extents) / 2.0
        rot = trimesh.transformations.quaternion_from_matrix(obb.primitive.transform)  # w, x, y, z
        shape = client.createCollisionShape(client.GEOM_BOX, halfExtents=half.tolist(),
                                            collisionFramePosition=centre.tolist(),
                                            collisionFrameOrientation=[rot[1], rot[2], rot[3], rot[0]])
    elif mesh_m.is_convex:
        shape = client.createCollisionShape(client.GEOM_MESH, vertices=mesh_m.vertices.tolist())
    else:
        shape = client.createCollisionShape(client.GEOM_MESH, vertices=mesh_m.vertices.tolist(),
                                            indices=mesh_m.faces.ravel().tolist(),
                                            flags=client.GEOM_FORCE_CONCAVE_TRIMESH)
    if shape < 0:
        raise RuntimeError(f"{name}: PyBullet refused the collision shape")
    body = client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape,
                                  basePosition=list(position_m), baseOrientation=list(orientation_xyzw))
    client.changeDynamics(body, -1, lateralFriction=friction, restitution=restitution,
                          rollingFriction=rolling_friction_m, spinningFriction=0.0)
    check_part_aabb(client, body, mesh_m, position_m, orientation_xyzw, name=name)
    return body


def check_part_aabb(client, body: int, mesh_m: trimesh.Trimesh, position_m, orientation_xyzw, *,
                    name: str = "part", tolerance_m: float = 0.005) -> None:
    """Raise RuntimeError when the body's AABB does not match the mesh placed at the given pose."""
    rot = np.array(client.getMatrixFromQuaternion(list(orientation_xyzw))).reshape(3, 3)
    world_vertices = mesh_m.vertices @ rot.T + np.asarray(position_m)
    want_lo, want_hi = world_vertices.min(axis=0), world_vertices.max(axis=0)
    lo, hi = (np.asarray(v) for v in client.getAABB(body))
    short = np.maximum(lo - want_lo, want_hi - hi)  # > 0 where the AABB misses part of the mesh
    excess = np.maximum(want_lo - lo, hi - want_hi)
    if np.any(short > 1e-9) or np.any(excess > tolerance_m):
        raise RuntimeError(
            f"{name}: PyBullet AABB {lo.tolist()}..{hi.tolist()} does not match the mesh bounds "
            f"{want_lo.tolist()}..{want_hi.tolist()} (missing up to {short.max():.3g} m, excess up to "
            f"{excess.max():.3g} m); the part would not collide where it should")
