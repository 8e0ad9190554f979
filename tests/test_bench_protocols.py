"""The bench protocols a lab is handed for what the heap cannot pin (docs/bench-protocols.md, issue 44 item 5): the
CSV template is taken as it is, and its conditions are the rigs' defaults the protocols describe."""
from importlib import resources

from calibration.bench_tests import waves_rigs
from calibration.data.experiment import Experiment
from calibration.data.measurements import load_measurements
from calibration.data.setups import build_rig
from calibration.waves.targets import matched_tests

TEMPLATE = resources.files("beancal_assets").joinpath("bean_bean_bench_template.csv")


def test_the_template_loads_and_names_the_protocols_benches():
    meas = load_measurements(str(TEMPLATE))
    rigs = {c.rig for c, _ in meas.groups}
    assert rigs == {"bed_drop", "bed_roll", "bed_slide"} and rigs <= set(waves_rigs())
    # Every key the template writes is the protocol's value: the bench is the rig's default, but for the bed drop's
    # bed, 60 mm in the protocol (five bean lengths; the rig's 120 mm default is twice what the drop needs).
    protocol = {"bed_drop": {"bed_size_mm": 60.0}}
    for condition, _ in meas.groups:
        rig = build_rig(condition.rig, dict(condition.values))
        default = build_rig(condition.rig, protocol.get(condition.rig, {}))
        assert rig.setup() == default.setup(), condition


def test_the_waves_take_the_template_as_it_is():
    meas = load_measurements(str(TEMPLATE))
    tests = matched_tests(Experiment.paper(), {}, meas)
    assert [t.rig.name for t in tests] == ["repose", "bed_drop", "bed_roll", "bed_slide"]
    assert all(t.runs_per_point == waves_rigs()[t.rig.name] for t in tests[1:])
