"""A horizontal plate seed meter with the calibrated bean: the share of cells that leave with no bean, one, or more,
against the plate's speed. User code on the public API only (calibration.use, beans, pybullet).

The meter: a 120 mm plastic plate with 12 cells at its rim turns over a steel floor inside a steel ring; beans are
poured into a hopper over a third of it, whose downstream wall (the strike-off) clears the plate by 1 mm; past it a
discharge opening empties each cell, and the beans it held are counted.

    python examples/seed_meter.py [RESULT.json] [--speeds 1,2,4] [--beans 100] [--cells 24] [--seed 0]
"""
import argparse
import math

import numpy as np

from beans import random_orientation
from calibration.use import calibrated_bean

PLASTIC = {"restitution": 0.6, "static_friction": 0.35, "rolling_friction": 0.05}  # bean on the plate (assumed)
R, R_IN, TOP, N_CELLS, CELL_DEG = 0.060, 0.054, 0.0068, 12, 11.5    # plate radius, cell floor radius, m; cells
HOPPER_DEG, COUNT_DEG = (180.0, 300.0), 340.0    # the hopper from its back wall to the strike-off; the discharge


def box(c, half, r, deg, z):  # a static box part centred at polar (r, deg) and height z, yawed to face the axis
    a = math.radians(deg)
    return c.createMultiBody(0, c.createCollisionShape(c.GEOM_BOX, halfExtents=half), -1,
                             [r * math.cos(a), r * math.sin(a), z], c.getQuaternionFromEuler([0, 0, a]))


def build(c, bean):
    """Floor, ring, hopper walls (static) and the plate on a motorised revolute joint; returns the plate's id."""
    low = TOP + 0.001 + 0.04                                                       # walls clear the plate by 1 mm
    parts = ([box(c, [0.1, 0.1, 0.005], 0, 0, -0.005)]                            # steel floor, top at z = 0
             + [box(c, [0.0015, 0.0085, 0.045], R + 0.003, deg, 0.045) for deg in range(0, 360, 15)]  # the ring
             + [box(c, [0.0165, 0.001, 0.04], 0.045, deg, low) for deg in HOPPER_DEG]   # back wall, strike-off
             + [box(c, [0.001, 0.0055, 0.04], 0.028, deg, low) for deg in range(190, 300, 20)])  # inner wall
    for p in parts:
        bean.apply_material(c, p, "steel")
    shapes = [c.GEOM_CYLINDER] + [c.GEOM_BOX] * N_CELLS                            # hub + the teeth between cells
    half_tooth = math.radians((360 / N_CELLS - CELL_DEG) / 2)
    mid = (R - 0.001 + R_IN) / 2                                                    # teeth end 1 mm inside the ring
    centres = [[0, 0, 0]] + [[mid * math.cos(a), mid * math.sin(a), 0] for a in
                             np.radians(np.arange(N_CELLS) * 360 / N_CELLS + 180 / N_CELLS)]
    halves = [[0, 0, 0]] + [[(R - 0.001 - R_IN) / 2, mid * math.sin(half_tooth), (TOP - 0.0003) / 2]] * N_CELLS
    yaws = [[0, 0, 0, 1]] + [c.getQuaternionFromEuler([0, 0, math.atan2(p[1], p[0])]) for p in centres[1:]]
    shape = c.createCollisionShapeArray(shapes, radii=[R_IN] * (N_CELLS + 1), lengths=[TOP - 0.0003] * (N_CELLS + 1),
                                        halfExtents=halves, collisionFramePositions=centres,
                                        collisionFrameOrientations=yaws)
    plate = c.createMultiBody(0, -1, -1, [0, 0, (TOP + 0.0003) / 2], linkMasses=[0.3], linkCollisionShapeIndices=[shape],
                              linkVisualShapeIndices=[-1], linkPositions=[[0, 0, 0]], linkOrientations=[[0, 0, 0, 1]],
                              linkInertialFramePositions=[[0, 0, 0]], linkInertialFrameOrientations=[[0, 0, 0, 1]],
                              linkParentIndices=[0], linkJointTypes=[c.JOINT_REVOLUTE], linkJointAxis=[[0, 0, 1]])
    bean.apply_material(c, plate, "plastic")
    return plate


def fill(bean, speed_rad_s, n_beans=100, n_cells=24, seed=0):
    """{0: share of cells leaving empty, 1: with one bean, 2: with two or more} at ``speed_rad_s``."""
    rng, counts = np.random.default_rng(seed), []
    with bean.world() as w:
        c = w.client
        plate = build(c, bean)
        beans = set()
        for i in range(n_beans):                          # poured over the hopper, 12 a layer 11 mm apart
            a = math.radians(HOPPER_DEG[0] + 15 + 30 * (i % 4) + rng.uniform(-4, 4))
            r, z = 0.036 + 0.008 * (i // 4 % 3) + rng.uniform(-0.001, 0.001), TOP + 0.008 + 0.011 * (i // 12)
            beans.add(bean.create(c, [r * math.cos(a), r * math.sin(a), z], random_orientation(rng)))
        for _ in range(int(0.6 / bean.settings.time_step_s)):   # settle before the plate turns
            c.stepSimulation()
        c.setJointMotorControl2(plate, 0, c.VELOCITY_CONTROL, targetVelocity=speed_rad_s, force=20.0)
        passed = math.floor(-COUNT_DEG / (360 / N_CELLS))
        while len(counts) < N_CELLS + n_cells:              # the first turn's cells were filled at rest, or not at all
            c.stepSimulation()
            angle = math.degrees(c.getJointState(plate, 0)[0])
            k = math.floor((angle - COUNT_DEG) / (360 / N_CELLS))   # cells whose centre has passed the opening
            if k > passed:
                passed = k
                here = [b for b in beans if _in_cell(c.getBasePositionAndOrientation(b)[0])]
                counts.append(len(here))
                for b in here:                                       # the discharge: the cell empties
                    c.removeBody(b)
                    beans.discard(b)
    counts = np.array(counts[N_CELLS:])
    return {0: float(np.mean(counts == 0)), 1: float(np.mean(counts == 1)), 2: float(np.mean(counts >= 2))}


def _in_cell(pos):
    r, deg = math.hypot(pos[0], pos[1]), math.degrees(math.atan2(pos[1], pos[0])) % 360
    return R_IN - 0.003 < r < R + 0.001 and pos[2] < TOP and abs(deg - COUNT_DEG) < 360 / N_CELLS / 2


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("result", nargs="?", default=None, help="a beancal result file, e.g. beancal-reproduce/reproduce.json")
    ap.add_argument("--speeds", default="1,2,4", help="plate speeds, rad/s")
    ap.add_argument("--beans", type=int, default=80, help="beans poured into the hopper")
    ap.add_argument("--cells", type=int, default=24, help="cells counted at each speed (after a first turn)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--figure", default=None, help="PNG of the shares against speed")
    args = ap.parse_args(argv)
    speeds = [float(s) for s in args.speeds.split(",")]
    sets = {"the paper's values": None, **({"calibrated": args.result} if args.result else {})}
    shares = {}
    for label, source in sets.items():
        bean = calibrated_bean(source, materials={"plastic": PLASTIC})
        shares[label] = [fill(bean, v, args.beans, args.cells, args.seed) for v in speeds]
        for v, sh in zip(speeds, shares[label]):
            print(f"{label}, {v:g} rad/s ({v * R:.2f} m/s at the rim): empty {sh[0]:.0%}, one {sh[1]:.0%}, "
                  f"two or more {sh[2]:.0%}")
    if args.figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 3.5))
        for (label, rows), style in zip(shares.items(), ("--", "-")):
            for n, colour in ((0, "tab:red"), (1, "tab:green"), (2, "tab:blue")):
                ax.plot(speeds, [r[n] for r in rows], style, color=colour, marker="o",
                        label=f"{('empty', 'one bean', 'two or more')[n]}, {label}")
        ax.set(xlabel="plate speed, rad/s", ylabel="share of cells", ylim=(0, 1))
        ax.legend(fontsize=7)
        fig.savefig(args.figure, dpi=120, bbox_inches="tight")
    return shares


if __name__ == "__main__":
    main()
