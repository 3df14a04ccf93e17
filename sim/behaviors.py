"""The six behaviors of thesis 3.1.2, closed-loop on the object's current pose.

Pushes: the hand nearer the object goes to it, then moves 20 cm in the push direction.
Pull: the hand reaches behind the object and draws it 20 cm toward the robot. Grasps: the
hand approaches until it touches the object (or reaches it), closes, and lifts. Nothing here
decides an outcome: the effect is whatever the physics makes of the motion.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pybullet as pb

from bus_schema.sim import BEHAVIORS
from sim.arm import FINGERS_DOWN, FINGERS_FORWARD, Arm, Touch
from sim.robot_model import FINGER
from sim.world import DT, TABLE_TOP, TABLE_X, World

PUSH_DISTANCE = 0.20  # m, thesis 3.1.2
PARK = (-0.10, 0.36, 0.25)  # m: where the hand waits after a push (y on its own side)
PUSH_CLEARANCE = 0.05  # m from the object's side to the fist's centre as it comes down
PULL_MARGIN = 0.08  # m: a pulled object stops this far from the table's near edge
LIFT = 0.12  # m a grasped object is lifted
REACH_TOLERANCE = 0.03  # m: an approach that ends further than this did not reach
TRAVEL_SPEED = 0.8  # m/s of the hand in free space
APPROACH_SPEED = 0.4  # m/s down to the approach point of a grasp (it stops on touch)
FIST_DESCENT = 0.2  # m/s down beside an object to push it (gently: a touch, not a blow)
PUSH_SPEED = 0.25  # m/s while pushing or pulling
GRASP_SPEED = 0.2  # m/s closing in (side grasp) and lifting
VIA = 0.015  # m: how close the hand must pass a via point
# Directions in the robot frame (x backward, y right): left is -y, forward is -x.
DIRECTIONS = {
    "push-left": (0.0, -1.0),
    "push-right": (0.0, 1.0),
    "push-forward": (-1.0, 0.0),
    "pull": (1.0, 0.0),
}


@dataclasses.dataclass
class Result:
    """What happened: flags, touch events, duration (s), object pose samples at 30 Hz.

    Times (touches, samples) are sim seconds from the start of the behavior.
    samples: rows (t, x, y, z, qx, qy, qz, qw), sim time from the start of the behavior.
    reached: the hand got to the approach point; touched: the hand touched the object;
    closed_on_object: the fingers stopped on something (grasps only).
    """

    behavior: str
    object_id: int
    hand: str
    reached: bool = False
    touched: bool = False
    closed_on_object: bool = False
    reason: str = ""
    duration: float = 0.0
    touches: list[Touch] = dataclasses.field(default_factory=list)
    samples: list[tuple[float, ...]] = dataclasses.field(default_factory=list)


def nearer_hand(world: World, oid: int) -> str:
    """'r' for an object on the robot's right (y >= 0), else 'l'."""
    return "r" if world.pose(oid)[0][1] >= 0 else "l"


def act(world: World, oid: int, behavior: str, hand: str | None = None, on_sample=None) -> Result:
    """Run one behavior on object ``oid``; returns its Result (the world is left as it ends)."""
    if behavior not in BEHAVIORS:
        raise ValueError(f"behavior must be one of {BEHAVIORS}, got {behavior!r}")
    body = world.get(oid).body
    hand = hand or nearer_hand(world, oid)
    result = Result(behavior, oid, hand)
    start = world.steps  # times below count whole steps from here: exact at any clock

    def sample() -> None:
        arm.touching(body)  # touch sensing at 30 Hz through the whole behavior
        pos, orn = world.pose(oid)
        result.samples.append(((world.steps - start) * DT, *pos.tolist(), *orn.tolist()))
        if on_sample is not None:
            on_sample()

    arm = Arm(world, hand, sample)
    sample()
    if behavior in DIRECTIONS:
        _push(world, arm, oid, body, np.array(DIRECTIONS[behavior]), result)
    elif behavior == "top-grasp":
        _top_grasp(world, arm, oid, body, result)
    else:
        _side_grasp(world, arm, oid, body, result)
    result.touched = result.touched or bool(arm.touches)
    result.touches = [Touch(round(t.time / DT - start) * DT, t.link, t.force) for t in arm.touches]
    result.duration = (world.steps - start) * DT
    return result


def _approach(arm: Arm, above, at, orn, result: Result, body: int, fist: bool = False) -> bool:
    """From the ready pose, travel at the height of ``above`` to over the approach point,
    then down to it; False (and the reason) if out of reach. ``fist``: close the hand first
    (pushes: an open hand would straddle a narrow object)."""
    arm.grip(fist, seconds=0.2 if fist else 0.05)
    arm.ready()
    tool, _ = arm.tool_pose()
    arm.move((tool[0], tool[1], above[2]), orn, speed=TRAVEL_SPEED, tolerance=VIA)
    arm.move(above, orn, speed=TRAVEL_SPEED, tolerance=VIA)
    speed = FIST_DESCENT if fist else APPROACH_SPEED
    miss, touched = arm.move(at, orn, speed=speed, stop_on_touch=body)
    if miss > REACH_TOLERANCE and not touched:
        result.reason = f"approach point out of reach by {miss:.3f} m"
        arm.move(above, orn, speed=TRAVEL_SPEED, tolerance=VIA)
        _park(arm)
        return False
    result.reached = True
    return True


def _retreat(arm: Arm, d: np.ndarray) -> None:
    """After a push or pull: back off the object 3 cm, up above every object, then out to
    the arm's own side, where the hand stays (``PARK``) instead of going home: the way
    home (the arm hanging beside the torso) sweeps the space in front of the body, where a
    pulled object lies, and knocked it off the table; lifting from against the object
    could hook a rim and lift it."""
    tool, _ = arm.tool_pose()
    back = tool - 0.03 * np.array([d[0], d[1], 0.0])
    arm.move(back, FINGERS_DOWN, speed=PUSH_SPEED, tolerance=VIA)
    _park(arm)


def _park(arm: Arm) -> None:
    """Up to the parking height, then out to the arm's own side (see ``_retreat``)."""
    tool, _ = arm.tool_pose()
    arm.move((tool[0], tool[1], max(tool[2], PARK[2])), FINGERS_DOWN, speed=GRASP_SPEED,
             tolerance=VIA)  # fmt: skip
    side = 1.0 if arm.side == "r" else -1.0
    arm.move((PARK[0], side * PARK[1], PARK[2]), FINGERS_DOWN, speed=GRASP_SPEED, tolerance=VIA)


def _push(world: World, arm: Arm, oid: int, body: int, d: np.ndarray, result: Result) -> None:
    pos, _ = world.pose(oid)
    lo, hi = world.aabb(oid)
    half = (hi - lo) / 2
    lateral = abs(d[1]) > 0
    # the closed hand (a fist) is 2.5 cm across the pads and 2 cm deep
    clearance = (half[1] if lateral else half[0]) + PUSH_CLEARANCE
    height = TABLE_TOP + float(
        np.clip(0.5 * (hi[2] - TABLE_TOP), 0.026, 0.07)
    )  # pads clear the table
    at = np.array([pos[0] - d[0] * clearance, pos[1] - d[1] * clearance, height])
    above = at + np.array([0.0, 0.0, max(hi[2] + 0.05, 0.08) - height])
    if not _approach(arm, above, at, FINGERS_DOWN, result, body, fist=True):
        return
    travel = PUSH_DISTANCE
    if d[0] > 0:  # a pull stops with the object in front of the body, still on the table
        gap = clearance - half[0]  # the hand meets the object after this much travel
        room = (TABLE_X[1] - PULL_MARGIN) - (pos[0] + half[0])
        travel = float(np.clip(room + gap, gap, PUSH_DISTANCE))
    end = at + travel * np.array([d[0], d[1], 0.0])
    miss, _ = arm.move(end, FINGERS_DOWN, speed=PUSH_SPEED)
    if miss > REACH_TOLERANCE:
        result.reason = f"push stopped {miss:.3f} m short of its end (workspace limit)"
    _retreat(arm, d)
    world.settle(1.0, tick=arm.tick)  # the time course goes on while the object comes to rest


def _grasp_finish(world: World, arm: Arm, oid: int, body: int, result: Result, orn) -> None:
    arm.grip(True, seconds=0.4)
    result.closed_on_object = arm.aperture() > 0.004 and bool(arm.contact_force(body))
    tool, _ = arm.tool_pose()
    arm.move(tool + np.array([0.0, 0.0, LIFT]), orn, speed=GRASP_SPEED, tolerance=VIA)
    arm.hold(0.2)


def _top_grasp(world: World, arm: Arm, oid: int, body: int, result: Result) -> None:
    pos, orn = world.pose(oid)
    lo, hi = world.aabb(oid)
    spec = world.get(oid).spec
    yaw = pb.getEulerFromQuaternion(orn)[2]
    if spec.shape == "box" and spec.size[0] < spec.size[1]:
        yaw -= np.pi / 2  # close across the box's narrow side
    elif spec.shape != "box":
        yaw = 0.0
    yaw = (yaw + np.pi / 2) % np.pi - np.pi / 2
    tool_orn = pb.getQuaternionFromEuler((0.0, 0.0, yaw))
    grasp_z = max(TABLE_TOP + 0.03, hi[2] - 0.03)
    at = np.array([pos[0], pos[1], grasp_z])
    above = np.array([pos[0], pos[1], max(hi[2] + FINGER / 2 + 0.03, 0.08)])
    if not _approach(arm, above, at, tool_orn, result, body):
        return
    _grasp_finish(world, arm, oid, body, result, tool_orn)


def _side_grasp(world: World, arm: Arm, oid: int, body: int, result: Result) -> None:
    pos, _ = world.pose(oid)
    lo, hi = world.aabb(oid)
    height = TABLE_TOP + float(np.clip(0.5 * (hi[2] - TABLE_TOP), 0.025, 0.06))
    start = np.array([hi[0] + FINGER / 2 + 0.03, pos[1], height])
    above = start + np.array([0.0, 0.0, max(hi[2] + 0.05, 0.08) - height])
    if not _approach(arm, above, start, FINGERS_FORWARD, result, body):
        return
    centre = np.array([pos[0], pos[1], height])
    arm.move(centre, FINGERS_FORWARD, speed=GRASP_SPEED, stop_on_touch=body)
    _grasp_finish(world, arm, oid, body, result, FINGERS_FORWARD)
