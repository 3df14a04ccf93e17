"""One behavior carried out, the same for the hand's six (``sim.behaviors``) and the pushes
with a held tool (``sim.tool``): the caller checks its arguments, lets go of a held object
and plans; ``run_motion`` then samples the object's pose at 30 Hz (with touch sensing from the
moment the arm moves), keeps the arm still for ``STILL`` s when no hand can do it (the time
course goes on), else parks both arms, runs the behavior's own motion and fills in the
touches and the duration. (Not in the shipped placements' fingerprint: a placement depends
on the plans, made before this runs.)"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from sim.arm import SAMPLE_EVERY, Arm, Touch
from sim.world import DT, World

STILL = 0.5  # s the pose series runs on when the arm stays still (nothing to reach)


@dataclasses.dataclass
class Result:
    """What happened: flags, touch events, duration (s), object pose samples at 30 Hz.

    Times (touches, samples) are sim seconds from the start of the behavior.
    samples: rows (t, x, y, z, qx, qy, qz, qw), sim time from the start of the behavior.
    reached: the hand got to the approach point; touched: the hand touched the object;
    closed_on_object: the hand closed on the object and holds it (grasps only).
    reason: why the behavior did less than its whole motion (empty when it did it all).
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


def let_go_first(world: World) -> None:
    """A held object is let go of, and left to settle, before a behavior is planned."""
    if world.release() is not None:
        world.settle(1.0)


def run_motion(
    world: World,
    oid: int,
    result: Result,
    hand: str,
    motion: Callable[[Arm], None],
    on_sample: Callable[[], None] | None = None,
    sensed: Callable[[], bool] | None = None,
) -> Result:
    """Carry out a planned behavior on ``oid`` with ``hand`` ("": no hand can, the arm
    stays still) by ``motion(arm)``; ``sensed``: a touch of the object the arm's sensors
    do not feel (a held tool's), polled with every sample. Returns ``result``, filled in."""
    world.get(oid)  # an unknown object is refused before anything moves
    start = world.steps  # times below count whole steps from here: exact at any clock
    moving: list[Arm] = []
    felt = [False]

    def sample() -> None:
        if moving:
            moving[0].touching(oid)  # touch sensing at 30 Hz through the whole behavior
            if sensed is not None:
                felt[0] = felt[0] or sensed()
        pos, orn = world.pose(oid)
        result.samples.append(((world.steps - start) * DT, *pos.tolist(), *orn.tolist()))
        if on_sample is not None:
            on_sample()

    sample()
    if not hand:  # out of reach: the arm stays still; the time course goes on a while
        still = world.resting()  # a world at rest stays so: its clock alone goes on
        for k in range(1, round(STILL / DT) + 1):
            world.advance() if still else world.step()
            if k % SAMPLE_EVERY == 0:
                sample()
        result.duration = (world.steps - start) * DT
        return result
    for side in ("r", "l"):  # the plan starts from the parked arms (a reset parks them)
        other = Arm(world, side, sample)
        if np.abs(other.q_cmd - world.reach.park(side)).max() > 0.02:
            with other.free_space():
                other.park()
    arm = Arm(world, hand, sample)
    moving.append(arm)
    motion(arm)
    result.touched = result.touched or felt[0] or bool(arm.touches)
    result.touches = [Touch(round(t.time / DT - start) * DT, t.link, t.force) for t in arm.touches]
    result.duration = (world.steps - start) * DT
    return result
