"""User effect modules: checked, never replacing a built-in, and failing a run rather than the command."""

import pytest

from beans import BeanSpec, ContactPair, ContactParams
from rigs import DropRig

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)
PARAMS = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.0, 0.0))


EFFECT = '''
from beans.effects import Effect, EffectParameter

class Mine(Effect):
    name = "{name}"
    summary = explanation = reference = "test"
    strength = "k"
    parameters = {{"k": EffectParameter("1", {low}, {high}, {default}, "strength")}}

    def before_step(self, world):
        {body}
'''


@pytest.mark.parametrize("fields,needle", [
    (dict(name="mine", low=0.0, high=1.0, default=2.0, body="pass"), "needs low <= default <= high"),
    (dict(name="mine", low=1.0, high=0.0, default=0.5, body="pass"), "needs low <= default <= high"),
    (dict(name="air_drag", low=0.0, high=1.0, default=0.5, body="pass"), "a built-in effect has that name"),
])
def test_bad_user_effects_are_refused(tmp_path, fields, needle):
    from beans.effects import EffectRegistry
    module = tmp_path / "mine.py"
    module.write_text(EFFECT.format(**fields))
    with pytest.raises(ValueError, match=needle):
        EffectRegistry().load_module(module)

def test_an_effect_that_raises_fails_the_run(tmp_path, monkeypatch):
    from beans.effects import REGISTRY
    # The process-wide registry is restored afterwards: later runs must not record (or load) this module.
    monkeypatch.setattr(REGISTRY, "_classes", dict(REGISTRY._classes))
    monkeypatch.setattr(REGISTRY, "modules", list(REGISTRY.modules))
    module = tmp_path / "broken.py"
    module.write_text(EFFECT.format(name="broken_effect", low=0.0, high=1.0, default=0.5,
                                    body="raise RuntimeError('my bug')"))
    REGISTRY.load_module(module)
    obs = DropRig(bean=SPHERE, drop_height_mm=50.0).run(PARAMS.with_values({"effects.broken_effect.k": 0.5}), seed=0)
    assert obs.status == "failed" and "effect 'broken_effect' raised RuntimeError: my bug" in obs.reason
