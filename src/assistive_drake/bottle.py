"""The 0.5 L bottle: its fill masses and the spatial inertia of each fill (models/bottle.sdf)."""

from pydrake.multibody.tree import RotationalInertia, SpatialInertia

__all__ = ["BOTTLE_FILL_MASS_KG", "BOTTLE_HEIGHT_M", "BOTTLE_RADIUS_M", "bottle_spatial_inertia"]

#: Liquid fill of the 0.5 L bottle → total mass in kg (PET shell with cap: 0.05 kg).
BOTTLE_FILL_MASS_KG = {"empty": 0.05, "half": 0.30, "full": 0.55}
#: Geometry of the bottle model: radius and height, m.
BOTTLE_RADIUS_M = 0.036
BOTTLE_HEIGHT_M = 0.20
_BOTTLE_SHELL_KG = BOTTLE_FILL_MASS_KG["empty"]


def bottle_spatial_inertia(fill: str) -> SpatialInertia:
    """Spatial inertia of the bottle about its body origin (bottom centre, z up).

    A thin-walled PET shell (cap included) plus a solid column of water whose height is the
    fill fraction of the bottle; both are cylinders of the bottle's radius.
    """
    mass = BOTTLE_FILL_MASS_KG[fill]
    r, h = BOTTLE_RADIUS_M, BOTTLE_HEIGHT_M
    m_s = _BOTTLE_SHELL_KG
    I_side = m_s * (r**2 / 2 + h**2 / 12)  # thin-walled cylinder about its centre
    shell = SpatialInertia.MakeFromCentralInertia(
        m_s, [0, 0, h / 2], RotationalInertia(I_side, I_side, m_s * r**2))
    liquid_kg = mass - _BOTTLE_SHELL_KG
    if liquid_kg <= 0:
        return shell
    h_l = h * liquid_kg / (BOTTLE_FILL_MASS_KG["full"] - _BOTTLE_SHELL_KG)
    liquid = SpatialInertia.SolidCylinderWithMass(liquid_kg, r, h_l, [0, 0, 1])
    liquid = liquid.Shift([0, 0, -h_l / 2])  # about the bottom centre
    shell += liquid
    return shell
