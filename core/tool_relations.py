"""The features of a tool interaction (thesis 5.1): the object's perceived vector, the tool's,
and the relations between the two that a push with a held stick depends on.

Whether a push with a tool moves the object is a matter of geometry between them: whether
the stick's tip reaches past the object's centre line from where the fist can hold it,
whether the fist can get there, how much of the stick meets the object's face. The two
perceived vectors alone leave that relation for the learner to discover from a few hundred
pushes; here it is computed, per tool behavior (its push direction; a pull with a hook,
``sim.hook``, its own), from what perception saw of the two boxes (``core.features``: the
pose and the dimensions; no ground truth) and
from what the robot knows of its own body and of how it holds a tool (``GRIP``, the
clearances; where its fist can hold a stick, the body schema ``sim.body_schema`` computes
once from the arm's kinematics and ships as ``core/assets/tool_reach.npz``): the same
constants ``sim.tool`` moves the arm by.

A row is ``object (133) | tool (133) | relations (len(RELATIONS))``; ``layout`` names every
slot (``tool.`` and ``rel.`` prefixes).
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import numpy as np

from core.features import LAYOUT, SIZE

GRIP = 0.03  # m of the tool's length inside the fist, from its end
END_CLEARANCE = 0.03  # m from the object's side to the stick's end as it comes down
SIDE_CLEARANCE = 0.02  # m from the object's side to the stick's surface as it comes down
FIST_CLEARANCE = 0.05  # m from the object's side to the fist's centre, along the stick
CENTRE_PAST = 0.01  # m the stick reaches past the object's centre line, at least
BAR_CLEARANCE = 0.02  # m from the object's far side to a hook's bar as it comes down
TIP_MU = 0.6  # the friction an object slides on the table with (a pull's height: sim.hook)
LOWEST = 0.026  # m above the table: the lowest a stick (or a hook's bar) is held
PUSH_DISTANCE = 0.20  # m a push travels (thesis 3.1.2)
STICK_TOP = 0.06  # m above the table: the highest a push is made (sim.behaviors.PUSH_TOP)
MIN_PUSH = 0.08  # m: the shortest push the robot starts (sim.behaviors.MIN_SHIFT)
HOLD_WIDTH = 0.085  # m: the thickest the closed hand holds (sim.behaviors.GRASP_WIDTH)
SLENDER = 2.0  # a tool is at least this many times as long as it is thick (sim.tool)
SEEN_SLACK = 0.005  # m: how far a perceived box's side may be from the object's
#: The body schema: where each hand's fist can hold a stick (``sim.body_schema`` writes it)
REACH_MAP = Path(__file__).resolve().parent / "assets" / "tool_reach.npz"
REACH_GRID = {
    "hands": ("l", "r"),
    "x": (-0.76, 0.07, 0.02),  # robot frame (m): start, stop, step (numpy's arange)
    "y": (-0.50, 0.51, 0.02),
    "heights": (0.026, 0.043, 0.06),  # of the fist above the table (m): a stick's range
    "step": 0.02,
    "pushes": ("tool-push-left", "tool-push-right", "tool-push-forward", "tool-pull"),
    "push_length": 0.11,  # m: the shortest push (the clearance and MIN_PUSH), rounded up
}
#: tool behavior -> the push's direction (robot frame, x and y)
DIRECTIONS = {
    "tool-push-left": (0.0, -1.0),
    "tool-push-right": (0.0, 1.0),
    "tool-push-forward": (-1.0, 0.0),
    "tool-pull": (1.0, 0.0),  # with a hook (sim.hook): toward the body
}
PULL = "tool-pull"  # the hook's behavior; the others are the sticks' pushes
PUSHES = tuple(b for b in DIRECTIONS if b != PULL)
#: The direction a held tool points (robot frame, x and y): forward, away from the body.
POINTING = (-1.0, 0.0)

#: The relations, each a scalar (m unless said).
RELATIONS = (
    "rel.tool_length",  # the tool's longest perceived side
    "rel.tool_thickness",  # its second longest: what the fist closes on
    "rel.tool_reach",  # the length beyond the fist: what the tool adds to the hand's reach
    "rel.object_along_push",  # the object's footprint extent along the push
    "rel.object_across_push",  # ... across it
    "rel.object_along_stick",  # ... along the stick (robot x: the stick points forward)
    "rel.tip_past_centre",  # the tip's reach past the object's centre line, the fist in close
    "rel.tip_past_far_side",  # ... past its far side (negative: the tip falls short)
    "rel.reach_l",  # how far inside the left hand's reach its best hold's push starts (m)
    "rel.reach_r",  # ... the right hand's
    "rel.reach_hold",  # how far inside either hand's reach the best hold is
    "rel.fist_x",  # where the hand would hold it (robot frame), at the push's start
    "rel.fist_y",
    "rel.face_overlap",  # the share of the stick's contact that meets the object (0-1)
    "rel.height_ratio",  # the object's height over the stick's thickness
    "rel.length_ratio",  # the tool's reach over the object's extent along the stick
)
_POSE = {name: LAYOUT.index(name) for name in ("pos_x", "pos_y", "pos_z", "theta")}
_DIMS = [LAYOUT.index(name) for name in ("dim_x", "dim_y", "dim_z")]
_PRESENCE = LAYOUT.index("presence")
WIDTH = 2 * SIZE + len(RELATIONS)


def holdable(tool: np.ndarray) -> bool:
    """Whether an object perceived as ``tool`` looks like something the hand can hold by
    one end and push with: seen, its second longest side within the hand's grasp
    (``HOLD_WIDTH``) and its longest at least ``SLENDER`` times that: ``sim.tool``'s test, on
    the perceived box, each side given perception's error (``SEEN_SLACK``); the simulator
    refuses, by name, a tool its own test does not pass."""
    tool = np.asarray(tool, dtype=float)
    if tool.shape != (SIZE,) or tool[_PRESENCE] <= 0:
        return False
    length, thickness = np.sort(tool[_DIMS])[::-1][:2]
    thin = 0 < thickness - SEEN_SLACK <= HOLD_WIDTH
    return bool(thin and length + SEEN_SLACK >= SLENDER * (thickness - SEEN_SLACK))


def hooked(tool: np.ndarray) -> bool:
    """Whether an object perceived as ``tool`` looks like a hook lying on the table (an L of
    two bars, ``sim.hook``): seen, flat (its thinnest side within the hand's grasp and at
    most a third of the next), wider than the hand could hold across (its second side over
    ``HOLD_WIDTH``: the hand holds it by a bar at its edge) and at least 1.5 times as long
    as wide. A box is all the robot sees of it: a flat board of the same box would pass
    too (none is among the catalogue's objects); the simulator refuses, by name, a pull with
    what is no hook."""
    tool = np.asarray(tool, dtype=float)
    if tool.shape != (SIZE,) or tool[_PRESENCE] <= 0:
        return False
    length, width, thin = np.sort(tool[_DIMS])[::-1]
    flat = 0 < thin - SEEN_SLACK <= min(HOLD_WIDTH, width / 3)
    return bool(flat and width - SEEN_SLACK > HOLD_WIDTH and length + SEEN_SLACK >= 1.5 * width)


def can_do(tool: np.ndarray, behavior: str) -> bool | None:
    """Whether the perceived ``tool`` fits ``behavior``: a pull needs a hook (``hooked``), a
    push a stick (``holdable``); None when it looks like neither (the robot cannot tell)."""
    if not (holdable(tool) or hooked(tool)):
        return None
    return hooked(tool) if behavior == PULL else holdable(tool)


def bar_height(height: float, depth: float, thick: float) -> float:
    """Where a hook's bar (``thick`` m thick) meets an object ``height`` m tall, ``depth`` m
    along the pull: its axis's height above the table (m). Half the object's height, at most
    ``STICK_TOP`` (a push's stick), lower where the pull would tip the object rather than
    slide it: dragged at height h, an object of depth w slides before it tips while
    h < w / (2 mu) (its weight's moment about the near edge against the pull's; ``TIP_MU``
    the friction it slides on), h the top of the bar's face (its axis plus half its
    thickness: the contact may be anywhere on it); never below the fist's lowest hold."""
    low = max(LOWEST, thick / 2 + 0.008)
    return max(low, min(height / 2, STICK_TOP, depth / (2 * TIP_MU) - thick / 2))


def fingerprint() -> str:
    """A short hash of the relations' names and the shipped body schema: a model trained on
    other relations is another model."""
    digest = hashlib.sha256(" ".join(RELATIONS).encode())
    digest.update(REACH_MAP.read_bytes() if REACH_MAP.exists() else b"no reach map")
    return digest.hexdigest()[:16]


def layout() -> list[str]:
    """The names of a tool row's slots, in order."""
    return [*LAYOUT, *(f"tool.{name}" for name in LAYOUT), *RELATIONS]


def footprint(theta: float, dim_x: float, dim_y: float) -> tuple[float, float]:
    """The extent (m) of a box's footprint along the robot's x and along its y, for a box
    turned ``theta`` (rad) whose sides are ``dim_x`` and ``dim_y``."""
    c, s = abs(np.cos(theta)), abs(np.sin(theta))
    return float(c * dim_x + s * dim_y), float(s * dim_x + c * dim_y)


@functools.cache
def _reach_map() -> tuple:
    """The shipped body schema: (xs, ys, heights, signed distances hand x kind x height x X
    x Y; kinds: the hold, then each of ``REACH_GRID["pushes"]``)."""
    if not REACH_MAP.exists():
        raise FileNotFoundError(
            f"{REACH_MAP} is missing: `python -m sim.body_schema` writes the robot's reach map"
        )
    with np.load(REACH_MAP) as data:
        return data["xs"], data["ys"], data["heights"], data["sd"]


def reach_margin(hand: int, kind: str, points: np.ndarray, height: float) -> np.ndarray:
    """How far inside the reach of hand ``hand`` (``REACH_GRID["hands"]`` index) each of
    ``points`` (N x 2, robot frame x and y, m) is for ``kind`` ("hold", or a push of
    ``REACH_GRID["pushes"]`` starting there), the stick ``height`` m above the table: the
    body schema's signed distance, bilinear between its grid points, at its nearest height;
    a point off the grid is out of reach by its distance to the grid too."""
    xs, ys, heights, sd = _reach_map()
    k = 0 if kind == "hold" else 1 + REACH_GRID["pushes"].index(kind)
    grid = sd[hand, k, int(np.argmin(np.abs(heights - height)))]
    points = np.atleast_2d(np.asarray(points, dtype=float))
    px = np.clip(points[:, 0], xs[0], xs[-1])
    py = np.clip(points[:, 1], ys[0], ys[-1])
    off = np.hypot(points[:, 0] - px, points[:, 1] - py)
    fx, fy = np.interp(px, xs, np.arange(len(xs))), np.interp(py, ys, np.arange(len(ys)))
    i = np.minimum(fx.astype(int), len(xs) - 2)
    j = np.minimum(fy.astype(int), len(ys) - 2)
    a, b = fx - i, fy - j
    value = (
        grid[i, j] * (1 - a) * (1 - b) + grid[i + 1, j] * a * (1 - b)
        + grid[i, j + 1] * (1 - a) * b + grid[i + 1, j + 1] * a * b
    )  # fmt: skip
    return value - off


def relations(obj: np.ndarray, tool: np.ndarray, behavior: str) -> np.ndarray:
    """The ``RELATIONS`` of pushing the object whose perceived vector is ``obj`` with the
    tool whose perceived vector is ``tool`` (both ``core.features`` layout), by
    ``behavior`` (one of ``DIRECTIONS``); all zeros where either was not seen."""
    if behavior not in DIRECTIONS:
        raise ValueError(f"behavior must be one of {tuple(DIRECTIONS)}, got {behavior!r}")
    obj, tool = np.asarray(obj, dtype=float), np.asarray(tool, dtype=float)
    if obj[_PRESENCE] <= 0 or tool[_PRESENCE] <= 0:
        return np.zeros(len(RELATIONS))
    sides = np.sort(tool[_DIMS])[::-1]
    length, thickness = float(sides[0]), float(sides[1])
    reach = length - GRIP
    x, y = float(obj[_POSE["pos_x"]]), float(obj[_POSE["pos_y"]])
    height = float(obj[_DIMS[2]])
    ext_x, ext_y = footprint(float(obj[_POSE["theta"]]), *obj[_DIMS[:2]])
    d = np.array(DIRECTIONS[behavior])
    along, across = (ext_x, ext_y) if d[0] != 0 else (ext_y, ext_x)
    u = np.array(POINTING)
    height_above = min(height / 2, STICK_TOP)  # the stick meets it at half its height, at most
    if d[0] > 0:  # a hook's pull: its bar beyond the far side, the shaft beside the object
        hook_thick = float(sides[2])
        reach = length - GRIP - hook_thick / 2  # to the bar's axis
        span = thickness - hook_thick / 2  # from the shaft's axis to the bar's tip
        beside = ext_y / 2 + SIDE_CLEARANCE + hook_thick / 2
        past_centre = span - beside  # the bar's tip past the object's centre line
        bar_x = x - ext_x / 2 - BAR_CLEARANCE - hook_thick / 2
        past_far = bar_x + reach - (x + ext_x / 2 + FIST_CLEARANCE)  # the fist past its near side
        holds = [np.array([bar_x + reach, y - side * beside]) for side in (1, -1)]
        overlap = float(np.clip((span - SIDE_CLEARANCE - hook_thick / 2) / max(ext_y, 1e-6), 0, 1))
        thickness = hook_thick
        height_above = bar_height(height, ext_x, hook_thick)  # as low as not to tip it
    elif d[0] != 0:  # along the stick: its end comes down before the object and pokes it
        past_centre = past_far = -END_CLEARANCE  # the tip stops short, by design
        tip = np.array([x, y]) - d * (ext_x / 2 + END_CLEARANCE)
        holds = [tip - u * reach]
        overlap = min(thickness, across) / max(thickness, 1e-6)
    else:  # across it: beside the object, the fist nearer the body, the tip past its centre
        past_centre = reach - (ext_x / 2 + FIST_CLEARANCE)
        past_far = reach - (ext_x + FIST_CLEARANCE)
        beside = np.array([x, y]) - d * (ext_y / 2 + SIDE_CLEARANCE + thickness / 2)
        lo = ext_x / 2 + FIST_CLEARANCE  # the fist's nearest hold along the stick ...
        hi = max(lo, min(reach - CENTRE_PAST, reach - ext_x / 2 - 0.01))  # ... its farthest
        holds = [beside - u * c for c in np.linspace(hi, lo, 4)]
        overlap = float(np.clip((reach - lo + ext_x / 2) / max(ext_x, 1e-6), 0.0, 1.0))
    holds = np.array(holds)
    hands = [
        (
            float(reach_margin(hand, behavior, holds, height_above).max()),
            float(reach_margin(hand, "hold", holds, height_above).max()),
        )
        for hand in range(len(REACH_GRID["hands"]))
    ]
    return np.array(
        [
            length, thickness, reach, along, across, ext_x, past_centre, past_far,
            hands[0][0], hands[1][0], max(h[1] for h in hands),
            float(holds[0][0]), float(holds[0][1]), overlap,
            height / max(thickness, 1e-6), reach / max(ext_x, 1e-6),
        ]
    )  # fmt: skip


def row(obj: np.ndarray, tool: np.ndarray, behavior: str) -> np.ndarray:
    """A tool interaction's full row: the object's vector, the tool's, their relations."""
    obj, tool = np.asarray(obj, dtype=float), np.asarray(tool, dtype=float)
    if obj.shape != (SIZE,) or tool.shape != (SIZE,):
        raise ValueError(
            f"the object's and the tool's vectors must have {SIZE} values each, "
            f"got {obj.shape} and {tool.shape}"
        )
    return np.concatenate([obj, tool, relations(obj, tool, behavior)])


def rows(features: np.ndarray, behavior: str) -> np.ndarray:
    """Full rows of stored tool interactions (N x 2*SIZE: object | tool, as collected)."""
    features = np.atleast_2d(np.asarray(features, dtype=float))
    if features.shape[1] != 2 * SIZE:
        raise ValueError(f"a stored tool row has {2 * SIZE} values, got {features.shape[1]}")
    return np.stack([row(f[:SIZE], f[SIZE:], behavior) for f in features])


def geometry() -> np.ndarray:
    """The indices (in a full row) of the object's box and every relation: the set the
    learner is offered whatever ReliefF ranks them (``services.affordance.model``)."""
    names = ("pos_x", "pos_y", "pos_z", "theta", "dim_x", "dim_y", "dim_z")
    box = [LAYOUT.index(n) for n in names]
    return np.array([*box, *range(2 * SIZE, WIDTH)])
