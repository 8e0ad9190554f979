import pytest

from beans import ContactPair, ContactParams, Material


@pytest.mark.parametrize("field,value,allowed", [
    ("restitution", 0.0, r"\(0.0, 1.0\]"), ("restitution", 1.2, r"\(0.0, 1.0\]"),
    ("static_friction", -0.1, r"\[0.0, 10.0\]"), ("rolling_friction", float("nan"), r"\[0.0, 1.0\]"),
    ("static_friction", 1e300, r"\[0.0, 10.0\]"), ("rolling_friction", 2.0, r"\[0.0, 1.0\]"),
])
def test_contact_pair_errors_name_field_value_and_range(field, value, allowed):
    kwargs = dict(restitution=0.5, static_friction=0.5, rolling_friction=0.05)
    kwargs[field] = value
    with pytest.raises(ValueError, match=allowed) as err:
        ContactPair(**kwargs)
    assert field in str(err.value) and repr(value) in str(err.value)


def test_with_values_names_the_pair():
    p = ContactParams(ContactPair(0.5, 0.5, 0.05), ContactPair(0.5, 0.5, 0.05))
    assert p.with_values({"bean_steel.restitution": 0.3}).bean_steel.restitution == 0.3
    with pytest.raises(ValueError, match=r"bean_steel\.restitution"):
        p.with_values({"bean_steel.restitution": 2.0})
    with pytest.raises(ValueError, match="unknown parameter"):
        p.with_values({"bean_steel.stickiness": 2.0})


def test_material_moduli_consistent_with_table_1():
    bean = Material("bean", 1363.6, 0.34, 128.30)
    # Table 1: E = 343.84 MPa = 2 G (1 + nu) (docs/paper-notes.md, erratum 5).
    assert bean.elastic_modulus_mpa == pytest.approx(343.84, abs=0.01)
    with pytest.raises(ValueError, match="poisson_ratio"):
        Material("bean", 1363.6, 0.7, 128.3)
