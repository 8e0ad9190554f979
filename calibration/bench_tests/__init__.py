"""One home per bench test: what calibration knows about each rig beyond its physics.

A rig (rigs/) knows how to simulate a bench test and nothing of calibration. Its entry here (entries.py) holds
the rest, in one place: the lab noise a virtual lab adds to each reading, the condition spans a recommendation may
vary, the base parameter a diagnosis recalibrates with it (or why it cannot), the runs a waves design point gets,
its CPU cost, and what one run of each reading says about each bean-bean parameter. Whether it is a bean-bean test
is the rig's own ``bean_bean_contacts`` (physics: which contact pairs its world solves), read, never restated.

Every consumer (the virtual lab, diagnose's plan, recommend, the waves and their identifiability sentences, the
command's help texts) reads ``bench_test(rig)`` or one of the views below; a rig without an entry is refused by
``bench_test`` with a message naming the file to add it to, and tests/test_bench_tests.py fails for it.
"""
from __future__ import annotations

from types import MappingProxyType

from calibration.bench_tests.entries import ENTRIES
from calibration.bench_tests.entry import REGISTRY_FILE, BenchTest, Information
from calibration.errors import InputError
from rigs import RIGS


def _registry(entries=ENTRIES) -> MappingProxyType:
    out = {}
    for entry in entries:
        entry.check()
        if entry.rig in out:
            raise ValueError(f"{REGISTRY_FILE}: rig {entry.rig!r} has two entries")
        out[entry.rig] = entry
    noise: dict[str, float] = {}
    for entry in out.values():   # a reading means the same quantity on every rig (rigs/__init__.py): one noise
        for obs, s in entry.lab_noise.items():
            if noise.setdefault(obs, s) != s:
                raise ValueError(f"{REGISTRY_FILE}: {obs} has lab noise {noise[obs]} on one rig and {s} on {entry.rig}")
    return MappingProxyType(out)


BENCH_TESTS = _registry()


def bench_test(rig: str) -> BenchTest:
    """The entry of ``rig``; InputError naming the file to add it to when there is none."""
    try:
        return BENCH_TESTS[rig]
    except KeyError:
        known = ", ".join(sorted(BENCH_TESTS))
        if rig in RIGS:
            raise InputError(f"rig {rig!r} has no bench-test entry (its lab noise, spans, diagnosis parameter, ...): "
                             f"add one to {REGISTRY_FILE}; rigs with one: {known}") from None
        raise InputError(f"unknown rig {rig!r}; allowed: {known}") from None


def default_lab_noise() -> dict[str, float]:
    """The virtual lab's noise per reading, every rig's entry merged (they agree where readings are shared)."""
    return {obs: s for entry in BENCH_TESTS.values() for obs, s in entry.lab_noise.items()}


def diagnosable_rigs() -> tuple[str, ...]:
    return tuple(name for name, entry in BENCH_TESTS.items() if entry.diagnosed_parameter is not None)


def waves_rigs() -> dict[str, int]:
    """{rig: runs a waves design point gets by default} for every test the waves can match."""
    return {name: e.waves_runs_per_point for name, e in BENCH_TESTS.items() if e.waves_runs_per_point is not None}


def informative_readings() -> dict[tuple[str, str], Information]:
    """{(rig, reading): what one run of it says about the bean-bean parameters}, for every measured one."""
    return {(name, obs): info for name, e in BENCH_TESTS.items() for obs, info in e.information.items()}


__all__ = ["BenchTest", "Information", "BENCH_TESTS", "bench_test", "default_lab_noise", "diagnosable_rigs",
           "waves_rigs", "informative_readings", "REGISTRY_FILE"]
