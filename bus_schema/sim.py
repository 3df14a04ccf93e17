"""Messages of the simulator service: its RPC ops, the scene description, the state stream.

Poses are in the iCub root frame (x backward, away from the table; y to the robot's right;
z up), metres; orientations are quaternions (x, y, z, w); times are sim seconds.
"""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from bus_schema.arrays import NDArray
from bus_schema.bodies import (  # noqa: F401  (the contract's names, here as before)
    Body,
    BoxBody,
    BoxPart,
    CupBody,
    CylinderBody,
    CylinderPart,
    HookBody,
    MeshBody,
    MeshPart,
    ScenePart,
    SphereBody,
    SpherePart,
    UrdfBody,
)
from bus_schema.header import Message
from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request
from bus_schema.words import (  # noqa: F401  (the contract's word lists, here as before)
    BEHAVIORS,
    EFFECTS,
    TOOL_BEHAVIORS,
    Adjective,
    AnyBehavior,
    Behavior,
    Effect,
    Noun,
    NoWord,
    Pair,
    ToolBehavior,
)

#: The table the simulator offers (m, robot frame): its top's height and extent.
TABLE_TOP = -0.05  # an iCub's workspace, a little below the waist
TABLE_X = (-0.66, -0.05)  # near edge 5 cm in front of the waist, against the robot
TABLE_Y = (-0.40, 0.40)

#: The physics engines a simulator may run (``AFFORD_ENGINE``; ``sim.engine`` loads each
#: from ``sim/engines/<name>/``).
ENGINES = ("pybullet", "mujoco")
EngineName = Literal[ENGINES]
#: The shapes a custom object may have (``spawn``); each one's own fields are in Spawn's doc.
#: The same as ``sim.objects.SHAPES`` (a test keeps them equal: that module's code is part of
#: the shipped placements' fingerprint, and importing the contract there would stale them).
SHAPES = ("box", "cylinder", "sphere", "cup", "hook", "mesh", "urdf")
Shape = Literal[SHAPES]


class Pose(Reply):
    """pos: metres; orn: quaternion (x, y, z, w)."""

    pos: list[float]
    orn: list[float]


class ObjectInfo(Reply):
    """An object in the world: id, what it is (catalogue name or custom), tutor's labels."""

    id: int
    name: str
    noun: Noun | NoWord  # "" for a custom object: no noun is given to it
    shape: Shape
    adjectives: dict[Pair, Adjective]
    pose: Pose
    on_table: bool


# --- requests ---------------------------------------------------------------------------


class Reset(Request, tag="reset"):
    """Empty the world (table and robot stay) and reseed it."""

    seed: int = 0


class Spawn(Request, tag="spawn"):
    """Put an object on the table at (x, y) m with yaw (rad): a catalogue object by
    ``name`` (the ``catalogue`` op lists them), or a custom ``body`` (tagged by its shape)."""

    x: float
    y: float
    yaw: float = 0.0
    name: str = ""
    body: Body | None = None


class Place(Request, tag="place"):
    """Move an object by hand: upright and at rest at (x, y) on the table with yaw (rad)."""

    object: int
    x: float
    y: float
    yaw: float = 0.0


class Remove(Request, tag="remove"):
    """Take an object out of the world."""

    object: int


class Objects(Request, tag="objects"):
    """List the objects in the world with their poses."""


class State(Request, tag="state"):
    """Sim time, object poses and joint angles now."""


class Act(Request, tag="act"):
    """Run a behavior on an object; hand 'r' or 'l' (default: the nearer one). The reply
    carries the flags, touch events, the pose time series and the tutor's effect label."""

    behavior: Behavior
    object: int
    hand: Literal["", "r", "l"] = ""


class ToolAct(Request, tag="tool_act"):
    """Push ``object`` with ``tool``, another object on the table: the tool is put into
    the hand that can make the push (held by one end, pointing forward), the push is made
    with it and the tool is stood back where it was. A tool is a box or cylinder thin
    enough for the hand and at least twice as long as thick (else ``bad_request`` naming
    ``tool``). The reply is ``act``'s, the effect the tutor's label of ``object``'s move."""

    behavior: ToolBehavior
    object: int
    tool: int


class Settle(Request, tag="settle"):
    """Step the physics until every object is still, at most ``max_time`` s of sim time."""

    max_time: Annotated[float, msgspec.Meta(gt=0, le=30)] = 2.0


class Reach(Request, tag="reach"):
    """Move one hand's tool point to (x, y, z) m, fingers down (the calibration's poses).
    The hand stays there until the next behavior (``reached``: within 1 cm; ``error``: how
    far off). Checked first, nothing moved when the hand's way (from where it is, through
    the ready point, to the target) or the arm would pass through an object on the table:
    ``conflict``, naming it (``sim/safety.py``). ``check``: the check only; nothing moves."""

    hand: Literal["r", "l"]
    x: float
    y: float
    z: float
    check: bool = False


class ReachReply(Reply):
    reached: bool
    error: float
    tool: list[float]
    sim_time: float


class Catalogue(Request, tag="catalogue"):
    """The catalogue's objects: name, noun, shape, size, adjective labels; the thesis's 35,
    and with ``extras`` the objects served beside them (the hooks; spawned by name either
    way)."""

    extras: bool = False


class Placements(Request, tag="placements"):
    """The experiment's placements of the catalogue objects (thesis: 413), seeded: each
    clearly inside the arms' reach or clearly beyond it (margins), or with ``uniform``
    drawn uniformly over the table in front of the robot (no margins)."""

    seed: int = 0
    total: Annotated[int, msgspec.Meta(ge=1, le=10000)] = 413
    uniform: bool = False


# --- replies ----------------------------------------------------------------------------


class ResetReply(Reply):
    seed: int
    sim_time: float


class SpawnReply(Reply):
    object: ObjectInfo


class ObjectsReply(Reply):
    """``resets``: how many times the world was reset since the simulator started (a new
    table: an id may now be another object)."""

    objects: list[ObjectInfo]
    sim_time: float
    resets: int = 0


class StateReply(Reply):
    sim_time: float
    objects: list[ObjectInfo]
    joints: dict[str, float]


class TouchEvent(Reply):
    """time: sim s from the start of the behavior; link: palm, thumb or fingers; force: N."""

    time: float
    link: Literal["palm", "thumb", "fingers"]
    force: float


class ActReply(Reply):
    """samples: float64 N x 8 rows (t, x, y, z, qx, qy, qz, qw) at 30 Hz of sim time."""

    behavior: AnyBehavior
    object: int
    hand: Literal["r", "l"]
    effect: Effect
    reached: bool
    touched: bool
    closed_on_object: bool
    reason: str
    duration: float
    before: Pose
    after: Pose
    touches: list[TouchEvent]
    samples: NDArray
    engine: EngineName = "pybullet"  # the physics engine that carried it out


class EngineInfo(Request, tag="info"):
    """Which physics engine this simulator runs, and its version."""


class EngineInfoReply(Reply):
    engine: EngineName
    version: str
    dt: float  # s: the physics step
    seed: int  # the world's seed now


class SettleReply(Reply):
    took: float
    sim_time: float


class CatalogueEntry(Reply):
    """tool: whether the hand can hold it to push with, hook: to pull with (``tool_act``);
    extra: not one of the thesis's 35 (served beside them; never in the thesis's runs)."""

    name: str
    noun: Noun | NoWord
    shape: Shape
    extents: list[float]
    mass: float
    adjectives: dict[Pair, Adjective]
    tool: bool = False
    hook: bool = False
    extra: bool = False


class CatalogueReply(Reply):
    objects: list[CatalogueEntry]


class PlacementEntry(Reply):
    name: str
    index: int
    x: float
    y: float
    yaw: float
    reachable: bool


class PlacementsReply(Reply):
    placements: list[PlacementEntry]


# --- published / served -----------------------------------------------------------------


class SceneBody(Reply):
    """A body to rebuild elsewhere: parts (or a URDF path + scale), colour, pose. id 0 is
    static scenery (table, floor); the robot is kind 'robot' with its URDF."""

    id: int
    kind: Literal["robot", "scenery", "object"]
    name: str
    color: list[float]
    parts: list[ScenePart]
    path: str
    scale: float
    pose: Pose


class Scene(Message):
    """The scene description (served on a queryable; republished when bodies change)."""

    SCHEMA = "sim.Scene"
    VERSION = 2  # 2: each part tagged by its shape, with named sizes (1: positional dims)
    bodies: list[SceneBody]


class ObjectPose(Reply):
    id: int
    pos: list[float]
    orn: list[float]


class StateMsg(Message):
    """The state stream: object poses and joint angles (rad) at a sim time."""

    SCHEMA = "sim.State"
    VERSION = 1
    objects: list[ObjectPose]
    joints: dict[str, float]


SIM_RPC = register(
    Port(
        name="sim.rpc",
        template="{robot}/sim[/{instance}]/rpc",
        kind="rpc",
        service="simulator",
        users=("calibration", "experiment", "planner", "language", "concept"),
        doc="the simulated world: reset, spawn, remove, objects, state, act, tool_act, settle, "
        "reach, info (its engine)",
        ops={
            Reset: ResetReply,
            Spawn: SpawnReply,
            Remove: ObjectsReply,
            Place: SpawnReply,
            Objects: ObjectsReply,
            State: StateReply,
            Act: ActReply,
            ToolAct: ActReply,
            Settle: SettleReply,
            Reach: ReachReply,
            Catalogue: CatalogueReply,
            Placements: PlacementsReply,
            EngineInfo: EngineInfoReply,
        },
    )
)
SIM_SCENE = register(
    Port(
        name="sim.scene",
        template="{robot}/sim[/{instance}]/scene",
        kind="queryable",
        service="simulator",
        users=("kinect",),
        doc="bodies with their parts, colours and poses, to rebuild the scene",
        message=Scene,
    )
)
SIM_STATE = register(
    Port(
        name="sim.state",
        template="{robot}/sim[/{instance}]/state",
        kind="stream",
        service="simulator",
        users=("kinect",),
        doc="object poses and joint angles, 30 Hz of sim time while acting, 30 Hz when idle",
        message=StateMsg,
        congestion="drop",
    )
)
