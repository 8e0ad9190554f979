"""bench/run_ledger.py: a cache's runs packed small and unpacked serve a rerun the same numbers without simulating
(how a full-scale benchmark resumes in another session). Small world: a one-sphere bean dropped 50 mm."""
import json

from beans import BeanSpec, ContactPair, ContactParams
from bench.run_ledger import BULKY, pack, unpack
from calibration.run.runner import RunCache, Runner, grid_specs
from rigs import DropRig

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)
PARAMS = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.0, 0.0))


def test_a_packed_cache_serves_a_rerun_without_simulating(tmp_path, monkeypatch):
    import dataclasses
    # Runs without user effect modules (a test before this one may have loaded one; pack leaves such runs out).
    specs = [dataclasses.replace(s, effect_modules=())
             for s in grid_specs(DropRig(bean=SPHERE, drop_height_mm=50.0), PARAMS, [{}], repeats=2)]
    made = Runner(tmp_path / "made", jobs=1, progress=False).run(specs).observations
    # A bulky entry, as a heap's photo: dropped from the ledger, everything else kept.
    path = RunCache(tmp_path / "made")._path(specs[0].key())
    entry = json.loads(path.read_text())
    assert pack(tmp_path / "made", tmp_path / "ledger.json.gz") == 2
    assert unpack(tmp_path / "ledger.json.gz", tmp_path / "fresh") == (2, 0)
    assert unpack(tmp_path / "ledger.json.gz", tmp_path / "fresh") == (0, 2)  # kept, not rewritten

    import calibration.run.runner as runner_module

    def no_simulation(*args, **kwargs):
        raise AssertionError("a run was simulated although the ledger holds it")
    monkeypatch.setattr(runner_module, "execute", no_simulation)
    again = Runner(tmp_path / "fresh", jobs=1, progress=False).run(specs).observations
    assert [o.values for o in again] == [o.values for o in made]
    assert all(o.metadata["from_ledger"] for o in again)
    assert not set(BULKY) & set(again[0].metadata)
    assert entry["observation"]["metadata"]["wall_s"] == again[0].metadata["wall_s"]


def test_a_cache_made_under_the_old_address_is_moved_only_where_the_code_is_the_same(tmp_path, monkeypatch):
    """bench.run_ledger.rekey and pack: runs cached under the pre-2026-12-24 address (every file of beans/ and rigs/) are
    written under today's (the rig's own modules) when their old address, recomputed from the current files, is
    theirs: then this code made them. A run made by other code (another fingerprint) is left, and not served."""
    import calibration.run.spec as spec_module
    from bench.run_ledger import _legacy_code_fingerprint, rekey
    import dataclasses
    # Runs without user effect modules (a test before this one may have loaded one: those are never rekeyed, the
    # old address held the modules' digests, which an observation does not record).
    specs = [dataclasses.replace(s, effect_modules=())
             for s in grid_specs(DropRig(bean=SPHERE, drop_height_mm=50.0), PARAMS, [{}], repeats=2)]
    legacy = _legacy_code_fingerprint()
    monkeypatch.setattr(spec_module, "code_fingerprint", lambda rig: legacy)
    made = Runner(tmp_path / "old", jobs=1, progress=False).run(specs[:1]).observations
    monkeypatch.setattr(spec_module, "code_fingerprint", lambda rig: "other code")
    Runner(tmp_path / "old", jobs=1, progress=False).run(specs[1:])
    monkeypatch.undo()
    assert rekey(tmp_path / "old") == (1, 1)

    import calibration.run.runner as runner_module
    cache = RunCache(tmp_path / "old")
    assert cache.get(specs[0].key(), specs[0]).values == made[0].values   # served under today's address
    assert cache.get(specs[1].key(), specs[1]) is None                      # other code's run: not served
    # A ledger keeps only what today's code can find: the moved run, not its old-address copy nor other code's.
    assert pack(tmp_path / "old", tmp_path / "ledger.json.gz") == 1

    def no_simulation(*args, **kwargs):
        raise AssertionError("a run was simulated although the rekeyed cache holds it")
    monkeypatch.setattr(runner_module, "execute", no_simulation)
    assert Runner(tmp_path / "old", jobs=1, progress=False).run(specs[:1]).observations[0].values == made[0].values


def test_runs_of_a_results_neutral_edit_are_carried_only_when_reruns_match_exactly(tmp_path, monkeypatch):
    """bench.run_ledger.carry: runs cached by another commit's code (here: the drop rig's module with one more
    function, as a new bound or check would add) are found at that code's address, a seeded sample rerun with the
    current code, and when the reruns match to the last bit every run of the rig is served at the current address
    without simulating; a cache whose value the current code does not reproduce (an edit that changed results) is
    left whole, saying which run differed."""
    import dataclasses
    from pathlib import Path

    import calibration.run.runner as runner_module
    import calibration.run.spec as spec_module
    from bench.run_ledger import carry
    specs = [dataclasses.replace(s, effect_modules=())
             for s in grid_specs(DropRig(bean=SPHERE, drop_height_mm=50.0), PARAMS, [{}], repeats=3)]

    def other_commit(name, path):
        text = Path(path).read_text()
        return text + "\n\ndef _a_check_only_an_old_commit_had():\n    pass\n" if name == "rigs.drop" else text
    old_code = spec_module.fingerprint_of("drop", other_commit)
    assert old_code != spec_module.code_fingerprint("drop")
    for where in ("same", "changed"):
        monkeypatch.setattr(spec_module, "code_fingerprint", lambda rig: old_code)
        made = Runner(tmp_path / where, jobs=1, progress=False).run(specs).observations
        monkeypatch.undo()
        if where == "changed":   # as if the old code had given another rebound for one seed
            path = RunCache(tmp_path / where)._path(specs[1].key(code=old_code))
            entry = json.loads(path.read_text())
            entry["observation"]["values"]["rebound_mm"] += 1e-9
            path.write_text(json.dumps(entry))
        report = carry(tmp_path / where, other_commit, verify=3, log=lambda line: None)
        if where == "changed":
            n, checked, why = report["drop"]
            assert n == 0 and f"seed {specs[1].seed} reran" in why
            assert all(RunCache(tmp_path / where).get(s.key(), s) is None for s in specs)
            continue
        assert report == {"drop": (3, 3, "")}

        def no_simulation(*args, **kwargs):
            raise AssertionError("a carried run was simulated again")
        monkeypatch.setattr(runner_module, "execute", no_simulation)
        again = Runner(tmp_path / where, jobs=1, progress=False).run(specs).observations
        monkeypatch.undo()
        assert [o.values for o in again] == [o.values for o in made]
        assert all(o.metadata["carried_from"] == old_code for o in again)
