"""The custom objects ``sim.spawn`` takes, tagged by ``shape`` (``bus_schema.sim.SHAPES``)."""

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


class MeshBody(_Body, tag="mesh", kw_only=True):
    """An OBJ or STL file (a path on the simulator's host), scaled."""

    path: str
    scale: Scale = 1.0


class UrdfBody(_Body, tag="urdf", kw_only=True):
    """A URDF file (a path on the simulator's host), scaled."""

    path: str
    scale: Scale = 1.0


#: A custom object on the wire: ``{"shape": "box", "size": [0.05, 0.05, 0.1]}``, ...
Body = BoxBody | CylinderBody | SphereBody | CupBody | MeshBody | UrdfBody
