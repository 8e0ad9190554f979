"""A headless PyBullet world with settings suited to millimetre-sized bodies in SI units."""
from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
from dataclasses import dataclass

from beans._validate import in_range, non_negative, positive


@contextlib.contextmanager
def quiet_c_stdout():
    """Silence what PyBullet's C code prints ("pybullet build time", "argv[0]=") so that a command's output
    stays clean and its JSON parseable. Only for the import and the connection, never around a run."""
    streams = (sys.stdout, sys.stderr)
    for stream in streams:
        stream.flush()
    try:
        fds = [stream.fileno() for stream in streams]
    except (AttributeError, ValueError, OSError):  # pytest capture or a StringIO: nothing to redirect
        yield
        return
    # Ctrl-C and SIGTERM are deferred while fds 1 and 2 point at /dev/null and delivered once they are back: an
    # interrupt raised inside the finally below had left them there, and the CLI's last line went nowhere (CI,
    # 2026-12-24: exit 143, stderr empty). Deferred at Python's level (a handler that notes them): Python runs
    # handlers in the main thread whichever thread the OS gave the signal to, where a blocked mask in the main
    # thread lets the signal through to another thread (BLAS's, loky's).
    deferred: list[int] = []
    handlers = {}
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(signum) is not None:    # None: set outside Python, left as it is
                handlers[signum] = signal.signal(signum, lambda signum, frame: deferred.append(signum))
    saved = [os.dup(fd) for fd in fds]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in fds:
            os.dup2(devnull, fd)
        yield
    finally:
        _flush_c_stdio()  # C stdio buffers when stdout is a pipe: flush into /dev/null, not after restoring
        for fd, keep in zip(fds, saved):
            os.dup2(keep, fd)
            os.close(keep)
        os.close(devnull)
        for signum, handler in handlers.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(deferred):
            signal.raise_signal(signum)   # to the handler it would have met: now the streams are back


def _flush_c_stdio() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


with quiet_c_stdout():
    import pybullet
    from pybullet_utils import bullet_client


class _Client(bullet_client.BulletClient):
    """A BulletClient that keeps the functions it binds to its physics server. The stock client builds a new
    functools.partial (and calls inspect.isbuiltin) on every attribute lookup, which was 10 % of a slide run's
    wall time and 11 % of a drop's (127846 lookups in one slide; bench/bench_rig_speed.py)."""

    def __getattr__(self, name):
        attribute = super().__getattr__(name)
        if name != "disconnect":  # the stock client marks itself closed when disconnect is looked up
            self.__dict__[name] = attribute
        return attribute


# How often a single-bean rig checks its bean's state (World.bean_states): every step tripled the drop rig's cost;
# a blow-up found ten steps late is still a failed run, and no number is read from a state that was not checked
# before the run ends.
STATE_CHECK_STEPS = 10


@dataclass(frozen=True)
class WorldSettings:
    """Engine settings of one world.

    time_step_s : fixed step, s.
    contact_erp : Baumgarte error reduction of contacts. 0 makes restitution exact (a sphere dropped with
        e = 0.3 rebounds with 0.300 of its speed, against 0.35-0.37 at PyBullet's default 0.2, which feeds
        penetration back as velocity) at the cost of slow sinking in stacks; rigs with piles need > 0.
    restitution_velocity_threshold_m_s : below this approach speed Bullet applies no restitution. It must
        exceed the speed a resting body gains in one step (g dt = 1 cm/s at 1 ms): at 0 every resting contact
        "bounces" each step, which inflates the normal impulse and with it the friction limit (a block with
        mu = 0.3 held on to 22 deg instead of 16.7). 5 cm/s (a 0.13 mm hop) is far below every impact the
        bench tests measure (the drop test's is 2.7 m/s).
    contact_breaking_threshold_m : how far apart contact points are kept. Bullet's default 0.02 m is two
        bean lengths; it must exceed the distance a bean travels in one step (2.7 m/s x 0.25 ms = 0.7 mm at
        the drop test's impact) so speculative contacts stop it at the surface.
    split_impulse : correct penetration in a separate position-only pass (Bullet's split impulse) instead of
        feeding contact_erp x depth / dt back into the velocities. With that feedback, an impact that
        penetrates (depth ~ speed x dt) leaves faster than it came in: a sphere with e = 0.3 dropped 100 mm at
        dt 1 ms, contact_erp 0.2, rebounds to 0.190 of its height instead of e^2 = 0.09 (0.138 at 0.25 ms);
        with split impulse 0.085 (0.089). PyBullet applies it only between rigid bodies (createMultiBody with
        useMaximalCoordinates=True, on both sides: a multibody floor is solved without it) and only below its
        penetration threshold (-4 cm by default, i.e. never for seeds), so True also sets the threshold to 0.
        Its price: a box sliding down a plane (mu 0.5, same settings) slides as if mu were 2-4 % higher
        (0.511-0.519 from its distance at 28-32 deg; 0.503 without split impulse), and steps cost ~1.27x.
    solver_residual_threshold : the constraint solver stops before solver_iterations once the sum of squared
        velocity corrections of an iteration falls below this, (m/s)^2. PyBullet's default is 1e-7.
    """

    time_step_s: float = 2.5e-4
    gravity_m_s2: float = 9.81
    solver_iterations: int = 50
    contact_erp: float = 0.0
    restitution_velocity_threshold_m_s: float = 0.05
    contact_breaking_threshold_m: float = 0.002
    split_impulse: bool = False
    solver_residual_threshold: float = 1e-7

    def __post_init__(self):
        in_range("world", "time_step_s", self.time_step_s, 1e-6, 0.01)
        positive("world", "gravity_m_s2", self.gravity_m_s2)
        if not isinstance(self.solver_iterations, int) or self.solver_iterations < 1:
            raise ValueError(f"world.solver_iterations = {self.solver_iterations!r}: must be an integer >= 1")
        in_range("world", "contact_erp", self.contact_erp, 0.0, 1.0)
        non_negative("world", "restitution_velocity_threshold_m_s", self.restitution_velocity_threshold_m_s)
        positive("world", "contact_breaking_threshold_m", self.contact_breaking_threshold_m)
        non_negative("world", "solver_residual_threshold", self.solver_residual_threshold)


@dataclass
class BeanHandle:
    """A bean body in a world, with what effects need to know of it."""

    body: int
    mass_kg: float
    radius_m: float             # rolling radius (lever arm of rolling torques)
    equivalent_radius_m: float  # radius of the equal-volume sphere (drag area)
    restitution: float          # the body's base coefficients, which effects may modulate
    friction: float
    beans_mass_kg: float        # the beans' own mass (a slider's glued beans without carrier and load): what
    #                             per-bean forces (cohesion) scale with


class World:
    """A DIRECT-mode PyBullet client as a context manager.

    Each World owns its own physics server, so two worlds in one process do not interfere, and leaving the
    ``with`` block disconnects and frees it. Nothing is stored at module level.

    Rigs register their bean bodies and steel parts and advance time with :meth:`step`, which first lets
    every active effect (beans/effects/) act on the registered beans.
    """

    def __init__(self, settings: WorldSettings = WorldSettings(), effects=()):
        self.settings = settings
        self.effects = list(effects)
        self.beans: list[BeanHandle] = []
        self.bean_bodies: set[int] = set()
        self.steel_bodies: list[int] = []
        self.steel_order: dict[int, int] = {}  # body -> registration index (effects filter contacts by it)
        self.steel_links: dict[int, tuple[int, ...]] = {}  # body -> its base (-1) and links (effects' reach test)
        self.steel_restitution = 1.0
        # Glued beans that are not the world's beans (a bed's): body -> its links that are beans (None: all of it).
        # Effects between beans act at their contacts; effects on steel leave them out (a bed glued to a plate).
        self.bean_surfaces: dict[int, frozenset | None] = {}
        # What the effects read of this step's state, read once and shared (the steel parts' contacts and boxes:
        # beans/effects/base.py); emptied after every engine step.
        self.step_cache: dict = {}
        # What an effect keeps from step to step (the restitution it last set on each bean), by effect name.
        self.effect_state: dict = {}
        self._client = None

    @property
    def gravity_m_s2(self) -> float:
        return self.settings.gravity_m_s2

    def register_bean(self, body: int, model, coefficients, *, mass_kg: float | None = None,
                      beans_mass_kg: float | None = None) -> BeanHandle:
        """Make a body one of the world's beans (effects act on these). mass_kg: the body's mass (a slider's
        beans, carrier and load); beans_mass_kg: the beans' own (default: the body's)."""
        mass = float(mass_kg if mass_kg is not None else model.mass_kg)
        handle = BeanHandle(body=body, mass_kg=mass,
                            radius_m=float(model.rolling_radius_m),
                            equivalent_radius_m=float(model.spec.dimensions.equivalent_diameter_mm * 5e-4),
                            restitution=coefficients.bean_restitution, friction=coefficients.bean_friction,
                            beans_mass_kg=float(beans_mass_kg if beans_mass_kg is not None else mass))
        self.beans.append(handle)
        self.bean_bodies.add(body)
        return handle

    def register_bean_surface(self, body: int, links=None) -> None:
        """Glued beans a bean can touch (a bed's beans: their own static bodies, or ``links`` of a plate's)."""
        self.bean_surfaces[body] = None if links is None else frozenset(links)

    def is_bean(self, body: int, link: int) -> bool:
        """Whether (body, link) is a bean: one of the world's beans (any link: a sled's glued beans) or a glued one."""
        if body in self.bean_surfaces:
            links = self.bean_surfaces[body]
            return links is None or link in links
        return body in self.bean_bodies

    def register_steel(self, body: int, coefficients) -> None:
        self.steel_order[body] = len(self.steel_bodies)
        self.steel_links[body] = tuple(range(-1, self.client.getNumJoints(body)))
        self.steel_bodies.append(body)
        self.steel_restitution = coefficients.steel_restitution

    def step(self) -> None:
        """One engine step, effects first. An effect that raises fails the run (with its name and the error)
        instead of ending the whole command: a user's effect is code the rig cannot vouch for."""
        for effect in self.effects:
            try:
                effect.before_step(self)
            except Exception as exc:  # noqa: BLE001 -- reported as the run's failure reason
                from rigs.contract import SimulationFailure
                raise SimulationFailure(f"effect {effect.name!r} raised {type(exc).__name__}: {exc}") from exc
        self.client.stepSimulation()
        self.step_cache.clear()

    def bean_states(self, bounds_min_m, bounds_max_m, max_speed_m_s: float = 20.0):
        """(positions, velocities) of the registered beans as (N, 3) arrays, after checking they are sane.

        Raises SimulationFailure (rigs.contract) naming the reason when a state is not finite, a bean is outside
        the box [bounds_min_m, bounds_max_m] (fell through a part or flew away) or faster than max_speed_m_s
        (no bench test here gives a seed more than ~4 m/s; a faster bean is an engine blow-up). Every rig with
        many beans calls this, so a blow-up is reported the same way everywhere.
        """
        import numpy as np
        from rigs.contract import SimulationFailure
        c = self.client
        pos = np.array([c.getBasePositionAndOrientation(b.body)[0] for b in self.beans])
        vel = np.array([c.getBaseVelocity(b.body)[0] for b in self.beans])
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
            raise SimulationFailure("non-finite bean state (the engine blew up)")
        outside = np.any((pos < np.asarray(bounds_min_m)) | (pos > np.asarray(bounds_max_m)), axis=1)
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            raise SimulationFailure(f"{int(outside.sum())} beans left the world (fell through a part or flew away),"
                                    f" e.g. bean {i} at {np.round(pos[i] * 1e3, 1).tolist()} mm")
        speed = np.sqrt((vel ** 2).sum(axis=1))
        if speed.max() > max_speed_m_s:
            raise SimulationFailure(f"a bean moved at {speed.max():.1f} m/s, above the {max_speed_m_s} m/s no bench "
                                    "test can produce (the engine blew up)")
        return pos, vel

    def __enter__(self) -> "World":
        with quiet_c_stdout():
            c = _Client(connection_mode=pybullet.DIRECT)
        s = self.settings
        c.resetSimulation()
        c.setGravity(0.0, 0.0, -s.gravity_m_s2)
        c.setPhysicsEngineParameter(
            fixedTimeStep=s.time_step_s,
            numSubSteps=0,
            numSolverIterations=s.solver_iterations,
            contactERP=s.contact_erp,
            restitutionVelocityThreshold=s.restitution_velocity_threshold_m_s,
            contactBreakingThreshold=s.contact_breaking_threshold_m,
            contactSlop=0.0,
            deterministicOverlappingPairs=1,
            useSplitImpulse=int(s.split_impulse),
            splitImpulsePenetrationThreshold=0.0 if s.split_impulse else -0.04,
            solverResidualThreshold=s.solver_residual_threshold,
        )
        self._client = c
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self._client is not None:
            try:
                self._client.disconnect()
            finally:
                self._client = None

    @property
    def client(self):
        if self._client is None:
            raise RuntimeError("World is not open: use it inside a `with World(...) as world:` block")
        return self._client

    @property
    def time_step_s(self) -> float:
        return self.settings.time_step_s
