"""The URDF of the gantry and three-jaw grasper, written from ``GrasperGeometry``.

A URDF (rather than ``createMultiBody``) because PyBullet enforces prismatic joint limits
only for joints loaded with a ``<limit>``: the muscle mounts stop at 0..19 mm of
contraction and the pads at 0..10 mm of indentation. Joint names are looked up after
loading, so nothing depends on PyBullet's link ordering.

Frames: the base sits at the gantry origin; ``carriage_x``, ``carriage_y`` and ``hub``
translate by the joint values, so the hub origin is the grasper reference point. Mount
``k`` sits at the deflated muscle radius at angle ``120 k`` deg, its local x axis pointing
outward; its joint moves it inward (value = contraction). Pad ``k`` is the jaw face, one
jaw thickness inward of its mount; its joint moves it outward (value = indentation).
"""

from __future__ import annotations

import math

from sim.geometry import GrasperGeometry

CARRIAGE_MASS_KG = 0.5
HUB_MASS_KG = 0.08
MOUNT_MASS_KG = 0.1
PAD_MASS_KG = 0.1
"""Mount and pad are heavy enough that the explicit jaw spring between them (up to ~6 N/mm,
reduced mass 50 g) stays stable at 240 Hz (omega dt < 1.5)."""


def _inertial(mass: float) -> str:
    i = max(mass * 1e-4, 1e-7)
    return (
        f'<inertial><mass value="{mass}"/>'
        f'<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>'
    )


def _prismatic(
    name: str,
    parent: str,
    child: str,
    axis: str,
    lower: float,
    upper: float,
    origin: str = 'xyz="0 0 0"',
) -> str:
    return (
        f'<joint name="{name}" type="prismatic"><parent link="{parent}"/>'
        f'<child link="{child}"/><origin {origin}/><axis xyz="{axis}"/>'
        f'<limit lower="{lower}" upper="{upper}" effort="1000" velocity="10"/></joint>'
    )


def gantry_urdf(g: GrasperGeometry, reach: tuple[tuple[float, float], ...]) -> str:
    """URDF text; ``reach`` gives the (lower, upper) travel of the x, y, z carriages."""
    mm = 1e-3
    depth, width, height = g.pad_depth_mm * mm, g.pad_width_mm * mm, g.pad_height_mm * mm
    pad_box = f'<box size="{depth} {width} {height}"/>'
    pad_origin = f'<origin xyz="{depth / 2} 0 0"/>'
    parts = [
        '<?xml version="1.0"?><robot name="gantry_grasper">',
        f'<link name="base">{_inertial(0.0)}</link>',
        f'<link name="carriage_x">{_inertial(CARRIAGE_MASS_KG)}</link>',
        f'<link name="carriage_y">{_inertial(CARRIAGE_MASS_KG)}</link>',
        f'<link name="hub">{_inertial(HUB_MASS_KG)}<visual><geometry>'
        f'<cylinder radius="{g.muscle_radius_mm * mm}" length="0.002"/></geometry>'
        '<material name="ring"><color rgba="0.3 0.3 0.3 0.4"/></material></visual></link>',
        _prismatic("x", "base", "carriage_x", "1 0 0", *reach[0]),
        _prismatic("y", "carriage_x", "carriage_y", "0 1 0", *reach[1]),
        _prismatic("z", "carriage_y", "hub", "0 0 1", *reach[2]),
    ]
    radius = g.muscle_radius_mm * mm
    for k, angle in enumerate(g.jaw_angles_rad):
        origin = f'xyz="{radius * math.cos(angle)} {radius * math.sin(angle)} 0" rpy="0 0 {angle}"'
        parts += [
            f'<link name="mount_{k}">{_inertial(MOUNT_MASS_KG)}</link>',
            f'<link name="pad_{k}">{_inertial(PAD_MASS_KG)}'
            f"<collision>{pad_origin}<geometry>{pad_box}</geometry></collision>"
            f"<visual>{pad_origin}<geometry>{pad_box}</geometry>"
            '<material name="jaw"><color rgba="0.95 0.6 0.2 1"/></material></visual></link>',
            _prismatic(
                f"muscle_{k}", "hub", f"mount_{k}", "-1 0 0", 0.0, g.max_contraction_mm * mm, origin
            ),
            _prismatic(
                f"jaw_{k}",
                f"mount_{k}",
                f"pad_{k}",
                "1 0 0",
                0.0,
                g.max_indentation_mm * mm,
                f'xyz="{-g.jaw_thickness_mm * mm} 0 0"',
            ),
        ]
    parts.append("</robot>")
    return "".join(parts)
