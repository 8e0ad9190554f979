"""The calibrated bean in use: in a user's own PyBullet world (``calibrated_bean``) and exported to other DEM
engines (calibration.use.export).

    from calibration.use import calibrated_bean
    bean = calibrated_bean("beancal-reproduce/reproduce.json",
                           materials={"plastic": {"restitution": 0.6, "static_friction": 0.35, "rolling_friction": 0.05}})
    with bean.world() as world:
        plate = ...                                   # the user's parts, any PyBullet body
        bean.apply_material(world.client, plate, "plastic")
        body = bean.create(world.client, position_m=(0, 0, 0.05))
"""
from calibration.use.bean import BodyValues, CalibratedBean, bulk_world_settings, solve_materials
from calibration.use.load import calibrated_bean, parse_materials

__all__ = ["BodyValues", "CalibratedBean", "bulk_world_settings", "calibrated_bean", "parse_materials",
           "solve_materials"]
