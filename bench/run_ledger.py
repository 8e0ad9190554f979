"""A run cache's finished runs as one small file that can live in git, and back: long benchmarks resumed across
machines and sessions.

A full-scale heap takes ~4-8 CPU minutes and its cache entry ~250 kB, most of it the side photo and the beans'
positions (kept for figures). The ledger keeps every run's values, status, reason and what it was run with, and of
its metadata all but the bulky entries (``BULKY``); ``unpack`` writes them back as cache entries under the same
content addresses, so a benchmark run again with the same code finds them and simulates only what is missing. An
unpacked entry says so in its metadata (``from_ledger``); figures that need a photo or positions must rerun.

The content address covers the code that computes a run (``calibration.run.spec``: the modules of beans/ and rigs/
the run's rig imports, without docstrings), so a ledger serves only the code it was made with: after an edit of that
code its runs are simply not found. ``rekey`` moves a cache made under the address of before 2026-12-24 (every file
of beans/ and rigs/ as bytes) to today's, for the entries whose old address it can recompute from the current
files, which proves they were made by exactly this code.

``carry`` serves an edit that changes no result (a new bound, a clearer error, a check before the run) without
rerunning hours of heaps: the entries whose address under another commit's code is theirs are rerun in part
(``--verify`` of each rig's, seeded) with the current code, and only when every rerun gives the same status and the
same values to the last bit are all that rig's entries written under the current address (their metadata says
``carried_from``). A rig whose reruns differ is left whole: its edit changed results.

Usage: python -m bench.run_ledger pack CACHE_DIR LEDGER.json.gz [--rig repose]
       python -m bench.run_ledger unpack LEDGER.json.gz CACHE_DIR
       python -m bench.run_ledger rekey CACHE_DIR
       python -m bench.run_ledger carry CACHE_DIR --from COMMIT [--verify 2]
"""
import argparse
import gzip
import json
from pathlib import Path

from beans.atomic import atomic_path
from calibration.run.cache import RunCache
from rigs import RIGS, Observation

BULKY = ("side_image_png_b64", "heap")  # the photo and the beans' positions: most of a heap's entry


def pack(cache_dir: Path, ledger: Path, rig: str | None = None) -> int:
    """The cache's runs at today's address (the current code's: an entry of other code, or of the address before
    2026-12-24, or one made with user effect modules, would never be found again and is left out) into ``ledger``;
    returns how many."""
    from calibration.run.spec import RunSpec
    entries = {}
    for path in sorted(cache_dir.glob("*/*.json")):
        entry = json.loads(path.read_text())
        obs = entry["observation"]
        if rig and obs["rig"] != rig:
            continue
        if obs["rig"] not in RIGS or entry["key"] != RunSpec(rig=obs["rig"], setup=obs["setup"], params=obs["params"],
                                                             seed=obs["seed"]).key(obs["version"]):
            continue
        obs["metadata"] = {k: v for k, v in obs["metadata"].items() if k not in BULKY}
        entries[entry["key"]] = obs
    with atomic_path(ledger) as tmp, gzip.open(tmp, "wt") as fh:
        json.dump(entries, fh, sort_keys=True)
    return len(entries)


def unpack(ledger: Path, cache_dir: Path) -> tuple[int, int]:
    """(written, already there): an entry the cache holds is left as it is."""
    cache = RunCache(cache_dir)
    with gzip.open(ledger, "rt") as fh:
        entries = json.load(fh)
    written = kept = 0
    for key, obs in entries.items():
        if cache.get(key) is not None:
            kept += 1
            continue
        cache.put(key, Observation(**{**obs, "metadata": {**obs["metadata"], "from_ledger": True}}))
        written += 1
    return written, kept


def _legacy_code_fingerprint() -> str:
    """The address's code part before 2026-12-24: PyBullet's version and every .py file of beans/ and rigs/."""
    import hashlib

    import pybullet

    import beans
    import rigs
    h = hashlib.sha256(f"pybullet {getattr(pybullet, '__version__', '')} {pybullet.getAPIVersion()}".encode())
    for package in (beans, rigs):
        root = Path(package.__file__).parent
        for path in sorted(root.rglob("*.py")):
            h.update(str(path.relative_to(root.parent)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def rekey(cache_dir: Path) -> tuple[int, int]:
    """(moved, left): each entry whose pre-2026-12-24 address, recomputed from its observation and the current
    files, is its address is written again under the current one (its provenance is this code); others are left."""
    import hashlib

    from calibration.run.spec import RunSpec
    legacy = _legacy_code_fingerprint()
    cache = RunCache(cache_dir)
    moved = left = 0
    for path in sorted(Path(cache_dir).glob("*/*.json")):
        entry = json.loads(path.read_text())
        obs = entry["observation"]
        payload = json.dumps({"rig": obs["rig"], "setup": obs["setup"], "params": obs["params"], "seed": obs["seed"],
                              "version": obs["version"], "code": legacy, "effect_modules": []},
                             sort_keys=True, default=str)
        if hashlib.sha256(payload.encode()).hexdigest() != entry["key"]:
            left += 1
            continue
        key = RunSpec(rig=obs["rig"], setup=obs["setup"], params=obs["params"], seed=obs["seed"]).key(obs["version"])
        if cache.get(key) is None:
            cache.put(key, Observation(**obs))
        moved += 1
    return moved, left


def commit_source(commit: str):
    """``source(module name, path)`` giving a module's text at ``commit`` of this repository (git show)."""
    import subprocess
    root = Path(__file__).resolve().parents[1]

    def source(name: str, path: str) -> str:
        rel = Path(path).resolve().relative_to(root).as_posix()
        done = subprocess.run(["git", "-C", str(root), "show", f"{commit}:{rel}"], capture_output=True, text=True)
        if done.returncode != 0:
            raise ValueError(f"--from {commit}: {rel} is not in that commit ({done.stderr.strip()})")
        return done.stdout
    return source


def carry(cache_dir: Path, source, verify: int = 2, seed: int = 0, log=print) -> dict:
    """{rig: (carried, verified, why not or "")}: each rig's entries whose address under ``source``'s code
    (``calibration.run.spec.fingerprint_of``) is theirs, written under the current code's address when ``verify``
    of them (seeded choice), rerun now, give the same status and values exactly. Rigs whose code did not change
    have nothing to carry and are not listed."""
    import random

    from calibration.run.spec import RunSpec, code_fingerprint, execute, fingerprint_of
    cache = RunCache(cache_dir)
    by_rig: dict = {}
    old = {r: fingerprint_of(r, source) for r in RIGS}
    for path in sorted(Path(cache_dir).glob("*/*.json")):
        entry = json.loads(path.read_text())
        obs = entry["observation"]
        rig = obs.get("rig")
        if rig not in RIGS or old[rig] == code_fingerprint(rig):
            continue
        spec = RunSpec(rig=rig, setup=obs["setup"], params=obs["params"], seed=obs["seed"])
        if spec.key(obs["version"], code=old[rig]) == entry["key"]:
            by_rig.setdefault(rig, []).append((spec, obs))
    out = {}
    for rig, found in sorted(by_rig.items()):
        sample = random.Random(seed).sample(found, min(verify, len(found)))
        why = ""
        for spec, obs in sample:
            log(f"carry: {rig}: rerunning seed {spec.seed} to compare")
            now = execute(spec)
            if now.status != obs["status"] or now.values != obs["values"]:
                why = (f"seed {spec.seed} reran {now.status} {now.values} where the cache holds {obs['status']} "
                       f"{obs['values']}: the edit changed results")
                break
        if not why:
            for spec, obs in found:
                key = spec.key(obs["version"])
                if cache.get(key) is None:
                    cache.put(key, Observation(**{**obs, "metadata": {**obs["metadata"], "carried_from": old[rig]}}))
        out[rig] = (0 if why else len(found), len(sample), why)
    return out


def main():
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("pack", help="a cache's runs into a ledger")
    p.add_argument("cache", type=Path)
    p.add_argument("ledger", type=Path)
    p.add_argument("--rig", default=None, help="only this rig's runs")
    u = sub.add_parser("unpack", help="a ledger's runs into a cache")
    u.add_argument("ledger", type=Path)
    u.add_argument("cache", type=Path)
    r = sub.add_parser("rekey", help="a cache made under the pre-2026-12-24 address, under today's")
    r.add_argument("cache", type=Path)
    c = sub.add_parser("carry", help="runs made by another commit's code, under the current code's address, "
                                     "where reruns show the edit changed no result")
    c.add_argument("cache", type=Path)
    c.add_argument("--from", dest="commit", required=True, help="the commit whose code made the runs")
    c.add_argument("--verify", type=int, default=2, help="runs of each rig rerun and compared exactly (>= 1)")
    args = parser.parse_args()
    if args.command == "carry":
        if args.verify < 1:
            parser.error(f"--verify = {args.verify}: must be >= 1 (a carry unchecked proves nothing)")
        report = carry(args.cache, commit_source(args.commit), args.verify)
        if not report:
            print(f"nothing to carry: no run in {args.cache} was made by {args.commit}'s code where it differs")
        for rig, (n, checked, why) in report.items():
            print(f"{rig}: {n} runs carried ({checked} rerun, identical)" if not why else f"{rig}: left: {why}")
    elif args.command == "rekey":
        moved, left = rekey(args.cache)
        print(f"{moved} runs written under today's address in {args.cache}; {left} left (not made by this code)")
    elif args.command == "pack":
        print(f"{pack(args.cache, args.ledger, args.rig)} runs packed into {args.ledger}")
    else:
        written, kept = unpack(args.ledger, args.cache)
        print(f"{written} runs written into {args.cache} ({kept} were there)")


if __name__ == "__main__":
    main()
