"""Shapes on the wire, each tagged by ``shape``: the custom objects ``sim.spawn`` takes
(``bus_schema.sim.SHAPES``), and the primitive parts of the scene's bodies (``sim.scene``)."""

from __future__ import annotations

from typing import Annotated

import msgspec

from bus_schema.rpc import Reply

Radius = Annotated[float, msgspec.Meta(gt=0, le=0.5)]  # m
Height = Annotated[float, msgspec.Meta(gt=0, le=1.0)]  # m
Scale = Annotated[float, msgspec.Meta(gt=0, le=10)]


class _Body(Reply, tag_field="shape", forbid_unknown_fields=True):
    """A custom object, tagged by ``shape``: mass (kg), friction, colour 'r g b a'."""

    mass: Annotated[float, msgspec.Meta(gt=0, le=20)] = 0.1
    friction: Annotated[float, msgspec.Meta(ge=0, le=5)] = 0.6
    color: str = "0.7 0.7 0.7 1"


class BoxBody(_Body, tag="box", kw_only=True):
    """A box: size (x, y, z) m."""

    size: Annotated[
        list[Annotated[float, msgspec.Meta(gt=0, le=1.0)]], msgspec.Meta(min_length=3, max_length=3)
    ]


class CylinderBody(_Body, tag="cylinder", kw_only=True):
    radius: Radius
    height: Height


class SphereBody(_Body, tag="sphere", kw_only=True):
    radius: Radius


class CupBody(_Body, tag="cup", kw_only=True):
    """An open cup (a hollow cylinder), with a handle or not."""

    radius: Radius
    height: Height
    handle: bool = False


class HookBody(_Body, tag="hook", kw_only=True):
    """A hook (an L of two square bars, a tool to pull with): size (the shaft's length, the
    bar's span, the bars' thickness) m; the span at least twice the thickness, at most the
    length (the simulator says so by name)."""

    size: Annotated[
        list[Annotated[float, msgspec.Meta(gt=0, le=1.0)]], msgspec.Meta(min_length=3, max_length=3)
    ]


class MeshBody(_Body, tag="mesh", kw_only=True):
    """An OBJ or STL file (a path on the simulator's host), scaled."""

    path: str
    scale: Scale = 1.0


class UrdfBody(_Body, tag="urdf", kw_only=True):
    """A URDF file (a path on the simulator's host), scaled."""

    path: str
    scale: Scale = 1.0


#: A custom object on the wire: ``{"shape": "box", "size": [0.05, 0.05, 0.1]}``, ...
Body = BoxBody | CylinderBody | SphereBody | CupBody | HookBody | MeshBody | UrdfBody


class _ScenePart(Reply, tag_field="shape"):
    """A primitive of a body to rebuild, tagged by ``shape``; pos (m) and orn (quaternion
    x, y, z, w) in the body's frame."""

    pos: list[float]
    orn: list[float]


class BoxPart(_ScenePart, tag="box", kw_only=True):
    """half: the box's half extents (x, y, z), m."""

    half: list[float]


class CylinderPart(_ScenePart, tag="cylinder", kw_only=True):
    """A cylinder along its frame's z: radius and full length, m."""

    radius: float
    length: float


class SpherePart(_ScenePart, tag="sphere", kw_only=True):
    radius: float


class MeshPart(_ScenePart, tag="mesh", kw_only=True):
    """An OBJ or STL file on the simulator's host, scaled alike on every axis."""

    path: str
    scale: float


#: A scene part on the wire: ``{"shape": "box", "half": [...], "pos": [...], "orn": [...]}``
ScenePart = BoxPart | CylinderPart | SpherePart | MeshPart
