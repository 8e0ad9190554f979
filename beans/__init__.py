"""The particle model: a white kidney bean as a clump of spheres and its mapping onto PyBullet.

This is the only package that knows how a bean becomes a PyBullet body.
"""
from beans.geometry import BeanDimensions, ellipsoid_mesh, load_mesh
from beans.clump import SphereClump, ClumpFit, fit_clump, union_mass_properties
from beans.materials import Material, ContactPair, ContactParams
from beans.coefficients import BodyCoefficients, UnrepresentableContact, solve_body_coefficients
from beans.model import BeanSpec, BeanModel, build_bean_model
from beans.body import create_bean_body, random_orientation

__all__ = [
    "BeanDimensions", "ellipsoid_mesh", "load_mesh",
    "SphereClump", "ClumpFit", "fit_clump", "union_mass_properties",
    "Material", "ContactPair", "ContactParams",
    "BodyCoefficients", "UnrepresentableContact", "solve_body_coefficients",
    "BeanSpec", "BeanModel", "build_bean_model", "create_bean_body", "random_orientation",
]
