"""The object catalogue and object geometry as primitive parts (engine-neutral).

An object is described by an ``ObjectSpec``: a primitive (box, cylinder, sphere), a cup
(open top, hollow: a base disc and a ring of wall slabs, a handle on some), a hook (an L of
two bars: a tool to pull with, of the extras, ``EXTRAS``), a mesh file (OBJ/STL, with scale
and mass) or a URDF file. Primitives, cups and hooks become a list of ``Part`` s (shape,
dimensions, local pose, colour): the scene description that lets another process (the
Kinect), or any engine, build the same body.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

from sim.geometry import quat_from_euler

CATALOGUE = Path(__file__).resolve().parent / "assets" / "objects.toml"
#: Objects served beside the thesis's 35 (spawned by name; never in the thesis's runs)
EXTRAS = Path(__file__).resolve().parent / "assets" / "extras.toml"
SHAPES = ("box", "cylinder", "sphere", "cup", "hook", "mesh", "urdf")
NOUNS = ("box", "cylinder", "ball", "cup")

#: Adjective thresholds (the tutor's rule, thesis 3.4.2 leaves it to the tutor):
TALL_HEIGHT = 0.10  # m: taller than this is "tall", else "short"
THIN_WIDTH = 0.06  # m: narrowest horizontal extent up to this is "thin" (fits the hand)
CUP_WALLS = 12  # wall slabs around a cup (pybullet crashes past 16 parts per body)
CUP_WALL = 0.006  # m, wall and base thickness


class SpecError(ValueError):
    """An object description that cannot be built; ``field`` names the bad setting."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field


@dataclasses.dataclass(frozen=True)
class ObjectSpec:
    """What to spawn. Sizes in metres, mass in kg; colour 'r g b a' in [0, 1].

    box: size (x, y, z); cylinder and cup: radius, height (cup: handle); sphere: radius;
    hook: size (the shaft's length along x, the span of the hook's bar along y, the bars'
    square thickness; ``hook_parts``); mesh: path to an OBJ/STL file, scale; urdf: path to
    a URDF file, scale.
    """

    name: str
    shape: str
    noun: str = ""
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    height: float = 0.0
    handle: bool = False
    path: str = ""
    scale: float = 1.0
    mass: float = 0.1
    friction: float = 0.6
    color: str = "0.7 0.7 0.7 1"

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise SpecError("shape", f"shape must be one of {SHAPES}, got {self.shape!r}")
        if not (self.mass > 0 and math.isfinite(self.mass)):
            raise SpecError("mass", f"mass must be a positive number of kg, got {self.mass}")
        if self.shape in ("box", "hook") and not all(0 < s <= 1.0 for s in self.size):
            raise SpecError(
                "size", f"{self.shape} size must be three sizes in (0, 1] m, got {self.size}"
            )
        if self.shape == "hook" and not self.size[2] * 2 <= self.size[1] <= self.size[0]:
            raise SpecError(
                "size", "a hook's bar spans at least twice its thickness and at most the "
                f"shaft's length, got {self.size}",
            )  # fmt: skip
        if self.shape in ("cylinder", "cup") and not 0 < self.radius <= 0.5:
            raise SpecError(
                "radius", f"{self.shape} radius must be in (0, 0.5] m, got {self.radius}"
            )
        if self.shape in ("cylinder", "cup") and not 0 < self.height <= 1.0:
            raise SpecError("height", f"height must be in (0, 1] m, got {self.height}")
        if self.shape == "sphere" and not 0 < self.radius <= 0.5:
            raise SpecError("radius", f"sphere radius must be in (0, 0.5] m, got {self.radius}")
        if self.shape in ("mesh", "urdf") and not Path(self.path).is_file():
            raise SpecError("path", f"{self.shape} file not found: {self.path!r}")
        if self.shape in ("mesh", "urdf") and not 0 < self.scale <= 10:
            raise SpecError("scale", f"scale must be in (0, 10], got {self.scale}")

    @property
    def rgba(self) -> list[float]:
        return [float(v) for v in self.color.split()]

    @property
    def extents(self) -> tuple[float, float, float]:
        """Full extents (x, y, z) in the object's own frame, metres (meshes: unknown = 0)."""
        if self.shape in ("box", "hook"):
            return self.size
        if self.shape in ("cylinder", "cup"):
            return (2 * self.radius, 2 * self.radius, self.height)
        if self.shape == "sphere":
            return (2 * self.radius,) * 3
        return (0.0, 0.0, 0.0)


@dataclasses.dataclass(frozen=True)
class Part:
    """One primitive of a body: shape box|cylinder|sphere|mesh, dims, pose in the body frame.

    dims: box half extents (3); cylinder (radius, length); sphere (radius,); mesh (scale,).
    """

    shape: str
    dims: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orn: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    path: str = ""


def load_catalogue(path: Path = CATALOGUE) -> dict[str, ObjectSpec]:
    """The 35 objects by name (``EXTRAS``: the objects served beside them)."""
    with open(path, "rb") as handle:
        doc = tomllib.load(handle)
    specs = {}
    for raw in doc["object"]:
        raw = dict(raw)
        if "size" in raw:
            raw["size"] = tuple(raw["size"])
        specs[raw["name"]] = ObjectSpec(**raw)
    return specs


def adjectives(spec: ObjectSpec) -> dict[str, str]:
    """The tutor's adjective labels for an object, from its geometry.

    edgy-round: boxes and hooks are edgy (flat faces meeting at edges); balls, cylinders and
    cups are round (a curved surface dominates). short-tall: tall when the height exceeds
    TALL_HEIGHT. thin-thick: thin when the narrowest horizontal extent is at most
    THIN_WIDTH (it fits the hand's aperture with room to close).
    """
    x, y, z = spec.extents
    return {
        "edgy-round": "edgy" if spec.shape in ("box", "hook") else "round",
        "short-tall": "tall" if z > TALL_HEIGHT else "short",
        "thin-thick": "thin" if min(x, y) <= THIN_WIDTH else "thick",
    }


HANDLE_REACH = 0.022  # m a cup's handle stands out from its wall (to the bar's inner face)
HANDLE_BAR = 0.005  # m, half the handle bar's thickness


def footprint_extents(spec: ObjectSpec, yaw: float, angle: float, aabb=None) -> tuple[float, float]:
    """How far (m) the object's footprint reaches from its centre along the horizontal
    direction ``angle`` (rad, robot frame) and against it, when it stands upright with
    ``yaw``: a mug's handle makes the two differ. Meshes and URDFs: from their world
    ``aabb`` (lo, hi), the same both ways."""
    rel = angle - yaw
    if spec.shape in ("box", "hook"):  # a hook: its bounding box
        half = (spec.size[0] * abs(math.cos(rel)) + spec.size[1] * abs(math.sin(rel))) / 2
        return float(half), float(half)
    if spec.shape in ("cylinder", "sphere") or (spec.shape == "cup" and not spec.handle):
        return spec.radius, spec.radius
    if spec.shape == "cup":
        outer = spec.radius + HANDLE_REACH + HANDLE_BAR  # the handle points along +x
        along = outer * math.cos(rel) + HANDLE_BAR * abs(math.sin(rel))
        against = -outer * math.cos(rel) + HANDLE_BAR * abs(math.sin(rel))
        return max(spec.radius, along), max(spec.radius, against)
    if aabb is None:
        raise ValueError(f"a {spec.shape} object's extents need its aabb")
    lo, hi = aabb
    half = (abs(math.cos(angle)) * (hi[0] - lo[0]) + abs(math.sin(angle)) * (hi[1] - lo[1])) / 2
    return float(half), float(half)


def footprint_width(spec: ObjectSpec, yaw: float, angle: float, aabb=None) -> float:
    """Width (m) of the footprint along ``angle`` (see ``footprint_extents``)."""
    return sum(footprint_extents(spec, yaw, angle, aabb))


def parts(spec: ObjectSpec) -> list[Part]:
    """Primitive parts of a catalogue or primitive object, in its body frame (origin at
    the centre of its bounding box)."""
    if spec.shape == "box":
        return [Part("box", tuple(s / 2 for s in spec.size))]
    if spec.shape == "cylinder":
        return [Part("cylinder", (spec.radius, spec.height))]
    if spec.shape == "sphere":
        return [Part("sphere", (spec.radius,))]
    if spec.shape == "mesh":
        return [Part("mesh", (spec.scale,), path=str(Path(spec.path).resolve()))]
    if spec.shape == "cup":
        return _cup_parts(spec)
    if spec.shape == "hook":
        return hook_parts(spec)
    raise ValueError(f"{spec.shape} objects have no primitive parts")


def _cup_parts(spec: ObjectSpec) -> list[Part]:
    r, h = spec.radius, spec.height
    out = [Part("cylinder", (r, CUP_WALL), (0.0, 0.0, -h / 2 + CUP_WALL / 2))]
    slab = 2 * r * math.tan(math.pi / CUP_WALLS) + 0.002  # slabs overlap a little
    for i in range(CUP_WALLS):
        a = 2 * math.pi * i / CUP_WALLS
        ring = r - CUP_WALL / 2
        orn = quat_from_euler((0.0, 0.0, a))
        out.append(
            Part(
                "box",
                (CUP_WALL / 2, slab / 2, h / 2),
                (ring * math.cos(a), ring * math.sin(a), 0.0),
                orn,
            )
        )
    if spec.handle:
        reach = HANDLE_REACH
        for dz in (-h / 4, h / 4):
            out.append(Part("box", (reach / 2, 0.006, 0.005), (r + reach / 2, 0.0, dz)))
        out.append(Part("box", (HANDLE_BAR, 0.006, h / 4 + 0.005), (r + reach, 0.0, 0.0)))
    return out


def hook_parts(spec: ObjectSpec) -> list[Part]:
    """A hook's two bars, in the frame of its bounding box: the shaft along x at the box's
    -y side, the bar along y at its +x end, reaching from the shaft to the box's +y side
    (the two do not overlap)."""
    length, span, thick = spec.size
    half = thick / 2
    shaft = Part("box", (length / 2, half, half), (0.0, -span / 2 + half, 0.0))
    bar = Part("box", (half, (span - thick) / 2, half), (length / 2 - half, half, 0.0))
    return [shaft, bar]
