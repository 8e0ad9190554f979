"""The run cache: finished runs as JSON files named by their content address, never served when in doubt.

The address (``RunSpec.key``) covers everything that decides a run's numbers, including the source of the code
that computes it and the content of user effect modules (``calibration.run.spec``). Each entry carries
the SHA-256 of its own payload and the run it answers; an edited, truncated or misfiled entry is recomputed.
"""
from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

from beans.atomic import write_atomically
from calibration.log import logger
from calibration.run.spec import RunSpec
from rigs import RIGS, Observation


def _payload_digest(observation: dict) -> str:
    return hashlib.sha256(json.dumps(observation, sort_keys=True).encode()).hexdigest()


class RunCache:
    """Finished runs as JSON files named by their content address, each with a checksum of its payload."""

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)
        self.rejected = 0  # entries found but not trusted (edited, truncated, of another run): recomputed

    def _path(self, key: str) -> Path:
        return self.directory / key[:2] / f"{key}.json"

    def get(self, key: str, spec: RunSpec | None = None) -> Observation | None:
        """The stored run, or None when there is none or it cannot be trusted (then it is recomputed)."""
        path = self._path(key)
        if not path.is_file():
            return None
        try:
            entry = json.loads(path.read_text())
            obs = entry["observation"]
            if entry.get("sha256") != _payload_digest(obs):
                raise ValueError("checksum")
            observation = Observation(**obs)
            _check_observation(observation, spec)
            return observation
        except (OSError, ValueError, TypeError, KeyError):
            self.rejected += 1
            return None

    def put(self, key: str, observation: Observation) -> bool:
        """Store a finished run; False (with a warning) when its entry cannot be written (a folder in its place,
        a full disk): the run itself is kept by the caller, only a rerun will not find it."""
        path = self._path(key)
        obs = observation.as_dict()
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            write_atomically(path, json.dumps({"key": key, "sha256": _payload_digest(obs), "observation": obs}))
        except OSError as exc:
            logger.warning(f"run cache: could not store a run at {path} ({exc.strerror or exc}); the run is kept, "
                           "a rerun will compute it again")
            return False
        return True


def _check_observation(o: Observation, spec: RunSpec | None) -> None:
    """ValueError unless ``o`` is a well-formed observation of ``spec`` (status, finite values of the rig's
    observables when ok, the spec's rig, seed, params and setup)."""
    if o.status not in ("ok", "failed") or not isinstance(o.values, dict) or not isinstance(o.metadata, dict):
        raise ValueError("shape")
    if o.ok:
        names = RIGS[o.rig].observables
        if set(o.values) != set(names) or not all(isinstance(o.values[n], (int, float)) and math.isfinite(o.values[n])
                                                  for n in names):
            raise ValueError("values")
    if spec is not None and (o.rig, o.seed, o.params, o.setup) != (spec.rig, spec.seed, spec.params, spec.setup):
        raise ValueError("another run")
