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
    specs = grid_specs(DropRig(bean=SPHERE, drop_height_mm=50.0), PARAMS, [{}], repeats=2)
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
