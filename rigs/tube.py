"""The bottomless steel cylinder of the repose test, as wall segments driven upwards like the bench's lifted tube."""
from __future__ import annotations

import math
import time

import numpy as np

from rigs.contract import SimulationFailure
from rigs.heap import share_out_of_tube

N_SEGMENTS = 24
GROUP_BEAN, GROUP_WALL, GROUP_FLOOR = 1, 2, 4   # collision groups: walls and floor touch beans only


def create_tube_walls(c, coeffs, diameter_mm: float, height: float) -> list[int]:
    """The cylinder (inner diameter ``diameter_mm``, ``height`` m) as N_SEGMENTS box segments, each its own heavy
    body (compounds lose children past 16; see tests/test_world.py)."""
    inner = diameter_mm * 5e-4
    thick = 0.002
    seg_len = 2 * (inner + thick) * math.tan(math.pi / N_SEGMENTS) + 0.0005
    walls = []
    for k in range(N_SEGMENTS):
        a = 2 * math.pi * k / N_SEGMENTS
        shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=[thick / 2, seg_len / 2, height / 2])
        pos = [(inner + thick / 2) * math.cos(a), (inner + thick / 2) * math.sin(a), height / 2 + 0.0002]
        w = c.createMultiBody(baseMass=100.0, baseCollisionShapeIndex=shape, basePosition=pos,
                              baseOrientation=c.getQuaternionFromEuler([0, 0, a]), useMaximalCoordinates=True)
        c.changeDynamics(w, -1, lateralFriction=coeffs.steel_friction, restitution=coeffs.steel_restitution,
                         rollingFriction=coeffs.steel_rolling_friction_m, spinningFriction=0.0,
                         linearDamping=0.0, angularDamping=0.0, activationState=c.ACTIVATION_STATE_DISABLE_SLEEPING)
        c.setCollisionFilterGroupMask(w, -1, GROUP_WALL, GROUP_BEAN)
        walls.append(w)
    return walls


class Tube:
    """The cylinder's wall segments as one driven body: each a heavy rigid body whose velocity is set every
    step and whose weight is cancelled, so the beans feel wall friction as on the bench but cannot push it."""

    def __init__(self, client, walls, gravity_m_s2):
        self.c, self.walls, self.gravity = client, walls, gravity_m_s2
        self.mass = client.getDynamicsInfo(walls[0], -1)[0]

    def hold(self):
        for w in self.walls:
            self.c.applyExternalForce(w, -1, [0, 0, self.mass * self.gravity],
                                      self.c.getBasePositionAndOrientation(w)[0], self.c.WORLD_FRAME)

    def drive(self, vz):
        for w in self.walls:
            self.c.resetBaseVelocity(w, [0, 0, vz], [0, 0, 0])
        self.hold()

    def park(self):
        """Stop, and touch nothing more: the lifted tube is gone from the heap."""
        for w in self.walls:
            self.c.resetBaseVelocity(w, [0, 0, 0], [0, 0, 0])
            self.c.setCollisionFilterGroupMask(w, -1, GROUP_WALL, 0)

    def remove_from_view(self):
        for w in self.walls:
            self.c.resetBasePositionAndOrientation(w, [0, 0, 10.0], [0, 0, 0, 1])


def settle_charge(world, tube: Tube, world_box, *, max_s: float, until: str, calm_mm_s: float) -> dict:
    """A charge poured into a standing tube settles: for ``max_s`` or, with ``until='calm'``, until it has stopped
    falling (the mean bean speed below ``calm_mm_s`` for 0.05 s; at most ``max_s``). The repose rig's fill and
    the hopper's. Returns the phase's wall and simulated seconds."""
    t0 = time.perf_counter()
    dt = world.settings.time_step_s
    steps = int(max_s / dt)
    hold, calm = max(1, int(0.05 / dt)), 0
    check = 10 if until == "calm" else 200
    done = 0
    for i in range(steps):
        tube.drive(0.0)
        world.step()
        done = i + 1
        if done % check == 0:
            _, vel = world.bean_states(*world_box)  # fails the run on NaN or a bean outside the world
            if until == "calm":
                slow = float(np.sqrt((vel ** 2).sum(axis=1)).mean()) < calm_mm_s * 1e-3
                calm = calm + check if slow else 0
                if calm >= hold:
                    break
    return {"wall_s": time.perf_counter() - t0, "simulated_s": done * dt}


def lift_tube(world, tube: Tube, beans, *, bound_m: float, world_box, speed_mm_s: float, diameter_mm: float,
              until: str, clearance: float):
    """The tube rises at ``speed_mm_s`` until its rim clears the heap (``until="clear"``: the rim 1 mm above the
    bounding sphere, radius ``bound_m``, of every bean whose centre lies inside the tube's footprint, checked every
    20 steps; after 4 diameters of lift the charge rode up with the tube and the run fails) or until the rim is
    ``clearance`` diameters up (``"fixed"``). Returns the phase's times and the trace [lift mm, share of beans out
    of the tube] every 20 steps."""
    c, dt = world.client, world.settings.time_step_s
    t0 = time.perf_counter()
    lift = speed_mm_s * 1e-3
    diameter = diameter_mm * 1e-3
    rise_needed = (clearance if until == "fixed" else 4.0) * diameter
    footprint = diameter / 2 + bound_m
    steps = 0
    trace = [[0.0, 0.0]]   # [lift mm, share of beans out of the tube]
    while steps * dt * lift < rise_needed:
        tube.drive(lift)
        world.step()
        steps += 1
        if steps % 200 == 0:
            world.bean_states(*world_box)
        if steps % 20 == 0:
            pos_now = np.array([c.getBasePositionAndOrientation(b)[0] for b in beans])
            rim = steps * dt * lift + 0.0002
            trace.append([round(steps * dt * lift * 1e3, 4), share_out_of_tube(pos_now, rim, diameter / 2)])
            inside = np.hypot(pos_now[:, 0], pos_now[:, 1]) < footprint
            if until == "clear" and (not inside.any()
                                               or rim > float(pos_now[inside, 2].max()) + bound_m + 0.001):
                break
    else:
        if until == "clear":
            raise SimulationFailure(f"the rim never cleared the heap after {rise_needed * 1e3:.0f} mm of lift:"
                                    " the charge rode up with the tube (jammed)")
    return {"wall_s": time.perf_counter() - t0, "simulated_s": steps * dt}, trace
