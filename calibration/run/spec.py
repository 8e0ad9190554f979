"""One run described: a rig's setup, the parameters, a seed. Its content address is the cache's key.

``RunSpec.of(rig, params, seed)`` is the one place a run is described; ``execute(spec)`` runs one in whatever
process or worker it lands.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from beans import ContactParams
from beans.effects import REGISTRY
from calibration.data.setups import rig_from_setup
from rigs import Observation, Rig
from rigs.contract import package_version


# The packages whose code computes a run (their modules a rig imports make its fingerprint).
RUN_PACKAGES = ("beans", "rigs")


@functools.lru_cache(maxsize=None)
def code_fingerprint(rig: str) -> str:
    """SHA-256 of what computes a run of ``rig``: PyBullet's version and every module of beans/ and rigs/ the rig's
    own module imports, directly or through others (``run_modules``), each as its syntax tree without docstrings.
    A changed line of that code makes a new cache (identical results cannot be shown without running them); an
    edited comment or docstring, or another rig's module, does not. Until 2026-12-24 the fingerprint was every
    file of both packages, so a new rig or a reworded docstring orphaned every cached heap (hours of CPU)."""
    return fingerprint_of(rig, lambda name, path: Path(path).read_text())


def fingerprint_of(rig: str, source) -> str:
    """``code_fingerprint`` of the rig's modules as ``source(module name, file path)`` gives their text: the
    current files, or another commit's (bench/run_ledger.py ``carry``). The modules are the ones the current files
    import: an address made with another import graph is not matched, never falsely matched."""
    import pybullet
    h = hashlib.sha256(f"pybullet {getattr(pybullet, '__version__', '')} {pybullet.getAPIVersion()}".encode())
    for name, path in run_modules(rig):
        h.update(name.encode())
        h.update(code_digest(source(name, path)).encode())
    return h.hexdigest()


def code_digest(source: str) -> str:
    """SHA-256 of a module's syntax tree with its docstrings removed (comments are not in the tree)."""
    import ast
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                node.body = node.body[1:] or [ast.Pass()]
    return hashlib.sha256(ast.dump(tree, annotate_fields=False).encode()).hexdigest()


def run_modules(rig: str) -> list[tuple[str, str]]:
    """(module name, file) of the rig's module and of every module of RUN_PACKAGES it imports, at any depth and
    wherever in the file (imports inside functions too), sorted by name. A package's __init__ counts when it is
    imported itself (``from beans import X``), not when only a submodule is (``from rigs.contract import X``:
    rigs/__init__.py lists the rigs, it computes none)."""
    import ast
    import importlib.util

    from rigs import RIGS
    if rig not in RIGS:
        raise ValueError(f"unknown rig {rig!r}; rigs: {', '.join(RIGS)}")

    def origin(name: str) -> str | None:
        try:
            found = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            return None
        return found.origin if found and found.origin and found.origin.endswith(".py") else None

    seen: dict[str, str] = {}
    stack = [RIGS[rig].__module__]
    while stack:
        name = stack.pop()
        if name in seen or name.split(".")[0] not in RUN_PACKAGES:
            continue
        path = origin(name)
        if path is None:
            continue
        seen[name] = path
        for node in ast.walk(ast.parse(Path(path).read_text())):
            if isinstance(node, ast.Import):
                stack += [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                stack.append(node.module)
                stack += [f"{node.module}.{a.name}" for a in node.names]  # a submodule imported by name
    return sorted(seen.items())


def file_digest(path: str) -> str:
    """SHA-256 of a user effect module's content (an edited file makes new runs)."""
    try:
        stat = Path(path).stat()
    except FileNotFoundError:  # loaded earlier in this process, deleted since: its content is unknown now
        return "missing"
    return _file_digest(str(path), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=64)
def _file_digest(path: str, mtime_ns: int, size: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class RunSpec:
    """One run: a rig's setup, the parameters (dotted keys), a seed, and its point in a batch."""

    rig: str
    setup: dict
    params: dict
    seed: int
    point: int = 0
    effect_modules: tuple = ()  # user effect files the worker must load first (--effect-module)

    @classmethod
    def of(cls, rig: Rig, params: ContactParams, seed: int, point: int = 0) -> "RunSpec":
        """The run of ``rig`` with ``params`` and ``seed``; records the user effect modules loaded now, which a
        worker process must load before it can build the effects."""
        return cls(rig=rig.name, setup=rig.setup(), params=params.as_dict(), seed=int(seed), point=point,
                   effect_modules=tuple(REGISTRY.modules))

    def physical(self) -> "RunSpec":
        """The run the engine makes: this spec without its measurement effects (a reading offset changes how
        the bench reads a run, not the run) and without the effects that are off (strength 0: never
        instantiated, beans/effects), so every reading of one run shares one simulation and one cache entry,
        and so does every candidate's run at strength 0 with the base model's (a diagnosis's grids all have
        that row: 263 of 1682 runs of a 7-roll set were the base model's again); ``read_as_bench`` puts the
        spec's parameters and readings back."""
        off = _effects_off(self.params)
        kept = {k: v for k, v in self.params.items() if not (_measurement_key(k) or _effect_name(k) in off)}
        return self if len(kept) == len(self.params) else dataclasses.replace(self, params=kept)

    def key(self, version: str | None = None, code: str | None = None) -> str:
        """The content address; ``code``: another fingerprint than the current code's (to find a run another
        commit made)."""
        payload = json.dumps({"rig": self.rig, "setup": self.setup, "params": self.params, "seed": self.seed,
                              "version": version or package_version(), "code": code or code_fingerprint(self.rig),
                              "effect_modules": [[m, file_digest(m)] for m in self.effect_modules]},
                             sort_keys=True, default=str)
        return hashlib.sha256(payload.encode()).hexdigest()


def _effect_name(key: str) -> str | None:
    """NAME of a dotted effect key effects.NAME.KEY; None for a base key."""
    return key.split(".")[1] if key.startswith("effects.") else None


def _measurement_key(key: str) -> bool:
    """Whether a dotted parameter key belongs to a measurement effect (effects.NAME.KEY of kind measurement)."""
    name = _effect_name(key)
    return name is not None and REGISTRY.get(name).kind == "measurement"


def _effects_off(params: dict) -> set[str]:
    """The effects in ``params`` that are off (``Effect.active``: strength 0): build_effects leaves them out of
    the world, so none of their keys can change the run."""
    return {name for name, values in ContactParams.from_dict(params).effect_values().items()
            if not REGISTRY.get(name)(**values).active}


def read_as_bench(spec: RunSpec, obs: Observation) -> Observation:
    """The observation of ``spec.physical()`` as ``spec``'s bench reads it: its measurement effects applied to
    the values (Effect.reads), its parameters ``spec``'s. The run itself is unchanged."""
    if spec.physical() is spec:
        return obs
    from beans.effects import build_effects
    values = dict(obs.values)
    if obs.ok:
        for effect in build_effects(ContactParams.from_dict(spec.params).effect_values()):
            if effect.kind == "measurement":
                values = effect.reads(spec.rig, values)
    return dataclasses.replace(obs, values=values, params=dict(spec.params))


def grid_specs(rig: Rig, params: ContactParams, points: list[dict[str, float]], repeats: int,
               first_seed: int = 0) -> list[RunSpec]:
    """Specs for ``points`` (each a dict of dotted parameter values) x ``repeats`` seeds on one rig."""
    return [RunSpec.of(rig, params.with_values(point), first_seed + r, point=p_index)
            for p_index, point in enumerate(points) for r in range(repeats)]


def execute(spec: RunSpec) -> Observation:
    """Run one spec (in whatever process or worker)."""
    for module in spec.effect_modules:
        if module not in REGISTRY.modules:
            REGISTRY.load_module(module)
    rig = rig_from_setup(spec.rig, spec.setup)
    return rig.run(ContactParams.from_dict(spec.params), seed=spec.seed)
