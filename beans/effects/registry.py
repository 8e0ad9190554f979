"""Effect classes by name, the built-ins plus those loaded from user modules, and the active effects of a run."""
from __future__ import annotations

import importlib.util
from pathlib import Path

from beans.effects.base import Effect
from beans.effects.catalogue import BUILTIN_EFFECTS

BUILTIN_NAMES = frozenset(cls.name for cls in BUILTIN_EFFECTS)


class EffectRegistry:
    """Effect classes by name: the built-ins plus those loaded from user modules."""

    def __init__(self):
        self._classes = {cls.name: cls for cls in BUILTIN_EFFECTS}
        self.modules: list[str] = []

    def names(self) -> list[str]:
        return list(self._classes)

    def default_candidates(self) -> list[str]:
        """The effects diagnose tests when not told which (see Effect.default_candidate)."""
        return [n for n, cls in self._classes.items() if cls.default_candidate]

    def get(self, name: str) -> type[Effect]:
        if name not in self._classes:
            raise ValueError(f"unknown effect {name!r}; known: {', '.join(self._classes)}")
        return self._classes[name]

    def load_module(self, path: str | Path) -> list[str]:
        """Import a user's Python file and register every Effect subclass defined in it. The file is code: it runs
        with the rights of whoever loads it. Whatever it raises while loading (SystemExit and KeyboardInterrupt
        included: a module has no business ending the command) is a ValueError naming the file."""
        path = Path(path).resolve()
        if not path.is_file():
            raise ValueError(f"effect module {str(path)!r}: no such file")
        if path.suffix != ".py":
            raise ValueError(f"effect module {str(path)!r}: must be a Python file ending in .py")
        spec = importlib.util.spec_from_file_location(f"beancal_user_effects_{abs(hash(str(path)))}", path)
        module = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(module)
        except BaseException as exc:  # noqa: BLE001 -- the boundary of user code
            what = type(exc).__name__ + (f": {exc}" if str(exc) else "")
            raise ValueError(f"effect module {str(path)!r} failed to load: {what}") from None
        found = []
        for obj in vars(module).values():
            if isinstance(obj, type) and issubclass(obj, Effect) and obj is not Effect and obj.name:
                if not obj.parameters or obj.strength not in obj.parameters:
                    raise ValueError(f"effect {obj.name!r} in {path.name}: needs parameters and a strength parameter")
                if obj.name in BUILTIN_NAMES:
                    raise ValueError(f"effect {obj.name!r} in {path.name}: a built-in effect has that name; give "
                                     "yours another (built-ins: " + ", ".join(sorted(BUILTIN_NAMES)) + ")")
                self._classes[obj.name] = obj
                found.append(obj.name)
        if not found:
            raise ValueError(f"effect module {str(path)!r}: defines no Effect subclass with a name")
        if str(path) not in self.modules:
            self.modules.append(str(path))
        return found


# One registry per process: effects loaded from user modules must be visible wherever runs are built.
REGISTRY = EffectRegistry()


def build_effects(effect_values: dict[str, dict[str, float]]) -> list[Effect]:
    """Instantiate the active effects from {name: {key: value}}; inactive (zero-strength) ones are left out."""
    out = []
    for name, values in effect_values.items():
        effect = REGISTRY.get(name)(**values)
        if effect.active:
            out.append(effect)
    return out
