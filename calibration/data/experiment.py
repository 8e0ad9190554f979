"""Experiment files: the bench measurements a calibration targets (TOML, same schema as assets/paper.toml)."""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from beans import BeanSpec
from calibration.data.paper import paper_bean_spec, paper_data
from calibration.data.setups import build_rig
from calibration.errors import InputError

PAPER_SOURCE = "embedded paper data (assets/paper.toml)"

REPOSE_SETUP_KEYS = ("n_seeds", "cylinder_diameter_mm", "cylinder_height_mm", "lift_speed_mm_s")
# The file's tables by type (assets/paper.toml's schema): these keys, where present, must be tables, and so must
# every entry of the ones marked with their children (a rig's [bench.RIG], a pair's [calibration.PAIR]).
TABLES = {"bench": True, "calibration": True, "calibration.bean_steel": True, "calibration.bean_bean.steepest_ascent":
          False, "bean": False, "bean.size": False, "bean.mass": False}


def _type_name(value) -> str:
    return {bool: "true/false", int: "a number", float: "a number", str: "text", list: "a list"}.get(type(value),
                                                                                                    type(value).__name__)


def check_tables(data: dict, where: str) -> None:
    """InputError naming the first key that should be a table and is not (``calibration = 5`` had started the
    calibration; ``[calibration] bean_steel = 5`` had ended in a TypeError)."""
    for dotted, children in TABLES.items():
        node, path = data, []
        for part in dotted.split("."):
            if not isinstance(node, dict) or part not in node:
                node = None
                break
            node, path = node[part], path + [part]
        if node is None:
            continue
        if not isinstance(node, dict):
            raise InputError(f"{where}: {dotted} = {node!r} is {_type_name(node)}; it must be a table "
                             f"([{dotted}] with keys under it, see assets/paper.toml)")
        if children:
            for key, value in node.items():
                if not isinstance(value, dict):
                    raise InputError(f"{where}: {dotted}.{key} = {value!r} is {_type_name(value)}; it must be a "
                                     f"table ([{dotted}.{key}] with keys under it, see assets/paper.toml)")


@dataclass(frozen=True)
class Experiment:
    """Parsed bench measurements (the schema of assets/paper.toml) and where they came from.

    ``Experiment.paper()`` is the embedded paper data; ``Experiment.load(path)`` reads a TOML file. The values a
    calibration needs are read by dotted path (``bench.drop.rebound_mm``) and checked with ``require``.
    """

    data: dict
    source: str = "experiment"

    @classmethod
    def paper(cls) -> "Experiment":
        return cls(paper_data(), PAPER_SOURCE)

    @classmethod
    def load(cls, path: str | Path | None) -> "Experiment":
        """The experiment in ``path`` (the embedded paper data when None); InputError names the file and problem."""
        if path is None:
            return cls.paper()
        path = Path(path)
        if not path.is_file():
            raise InputError(f"experiment file {str(path)!r}: " + ("is a folder; give the file in it" if path.is_dir()
                                                                    else "no such file"))
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise InputError(f"experiment file {str(path)!r}: not valid TOML ({exc})") from None
        if "bench" not in data:
            raise InputError(f"experiment file {str(path)!r}: needs a [bench.*] section (see assets/paper.toml)")
        check_tables(data, f"experiment file {str(path)!r}")
        return cls(data, str(path))

    def require(self, dotted: str):
        """A value by dotted path, or InputError naming the missing key."""
        node = self.data
        for part in dotted.split("."):
            if not isinstance(node, dict) or part not in node:
                raise InputError(f"{self.source}: missing key {dotted!r}")
            node = node[part]
        if isinstance(node, bool) or not isinstance(node, (int, float, list, str, dict)):
            raise InputError(f"{self.source}: key {dotted!r} has an unusable value {node!r}")
        return node

    def number(self, dotted: str, *, positive: bool = False) -> float:
        """A finite number by dotted path (> 0 with ``positive``: a measured height, angle or distance)."""
        value = self.require(dotted)
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"{self.source}: key {dotted!r} = {value!r}: must be a finite number")
        if positive and value <= 0:
            raise InputError(f"{self.source}: key {dotted!r} = {value!r}: must be > 0 (a measured value)")
        return float(value)

    def bench_value(self, rig, observable: str) -> float:
        """The bench's measured ``observable`` of ``rig`` ([bench.RIG] OBSERVABLE), checked as every measurement is:
        a finite number within what that rig could measure (``Rig.measurement_bounds``)."""
        value = self.number(f"bench.{rig.name}.{observable}")
        bounds = rig.measurement_bounds().get(observable)
        broken = None if bounds is None else bounds.violation(value)
        if broken:
            raise InputError(f"{self.source}: [bench.{rig.name}]: {observable} = {value:g} is not a measurement that "
                             f"bench could make: it {broken}")
        return value

    def check(self, keys) -> None:
        """Every key present and numeric (InputError for the first that is not)."""
        for key in keys:
            self.number(key)

    def calibration_settings(self, pair: str) -> dict:
        """The [calibration.PAIR] table (ranges, levels, repeats, ascent path), empty if absent."""
        return self.data.get("calibration", {}).get(pair, {})

    def repose_setup(self) -> dict:
        """The repose rig's bench setup keys that the experiment gives, checked against the rig's ranges (a preset
        may scale some down, but the file is checked whole as written)."""
        bench = self.data.get("bench", {}).get("repose", {})
        setup = {k: bench[k] for k in REPOSE_SETUP_KEYS if k in bench}
        try:
            build_rig("repose", setup, bean=self.bean)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{self.source}: [bench.repose]: {exc}") from None
        return setup

    @property
    def bean(self) -> BeanSpec:
        """The bean of the experiment: its [bean.size] / [bean.mass] where given, the paper's otherwise."""
        bean = self.data.get("bean", {})
        size, mass = bean.get("size", {}), bean.get("mass", {})
        kwargs = {k: size[k] for k in ("length_mm", "width_mm", "thickness_mm") if k in size}
        kwargs.update({k: mass[k] for k in ("density_kg_m3", "thousand_seed_weight_g") if k in mass})
        kwargs.update({k: bean[k] for k in ("n_spheres", "mass_source") if k in bean})
        try:
            return replace(paper_bean_spec(), **kwargs)
        except ValueError as exc:
            raise InputError(f"{self.source}: {exc}") from None
