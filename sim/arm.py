"""Cartesian control of one iCub-like arm: resolved-rate IK, the hand, touch sensing.

Behaviors move the arm along paths planned beforehand by ``sim.reach`` (joint angles at
waypoints of straight lines): ``follow`` commands them at a set speed of the hand, the
joints' position motors carry them out, so the arm does what the dry run checked whatever
the load on it (the physics only adds the motors' lag). ``move`` is the same controller
closed on a target: at 60 Hz the commanded angles take a damped least-squares step toward
the next point of a straight line (``ReachModel.step``, on the commanded angles). Joint limits
clip the angles, so a point outside the workspace is simply not reached, and the move
reports its error.

In free space (``Arm.free_space``: the world at rest, ``World.resting``, and the hand's way
planned clear of every object) the arm follows its commanded angles exactly and the
physics is not stepped; the sim clock and the samples go on as if it were. Only what the motors' lag
would add on the way is lost: the arm arrives at rest where it was sent, not a little
behind it. A kinematic move that brings any part of the robot within ``PROXIMITY`` of an
object goes back to the physics there, so that whatever the arm would touch on its way, it
touches through the engine's contacts.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Iterator

import numpy as np

from sim.geometry import quat_from_euler
from sim.reach import Line
from sim.robot_model import HAND_APERTURE, chain, hand_links, pads, tool_link
from sim.world import DT, World

CONTROL_HZ = 60.0  # IK updates per second of sim time
SAMPLE_HZ = 30.0  # recorded samples (and state messages) per second of sim time
CONTROL_EVERY = max(1, round(1.0 / (CONTROL_HZ * DT)))  # physics steps per IK update
SAMPLE_EVERY = max(1, round(1.0 / (SAMPLE_HZ * DT)))  # physics steps per sample
TOUCH_GAP = 0.001  # m: a hand link this close to the object touches it (skin contact)
PROXIMITY = 0.02  # m: a kinematic (free-space) move goes back to the physics this near an object

#: Tool orientations (x, y, z, w): fingers down (top grasp, pushes); fingers forward (side grasp).
FINGERS_DOWN = (0.0, 0.0, 0.0, 1.0)
FINGERS_FORWARD = quat_from_euler((0.0, np.pi / 2, 0.0))
#: Where ``ready`` raises the hand to (m; right arm, the left mirrors y).
READY_TOOL = (-0.22, 0.18, 0.12)
JOINT_SPEED = 1.5  # rad/s of the fastest joint in a posture change


@dataclasses.dataclass
class Touch:
    """A touch event: sim time (s), hand link name, summed normal force (N)."""

    time: float
    link: str
    force: float


class Arm:
    def __init__(self, world: World, side: str, on_sample: Callable[[], None] | None = None):
        if side not in ("r", "l"):
            raise ValueError(f"side must be 'r' or 'l', got {side!r}")
        self.world = world
        self.side = side
        self.on_sample = on_sample
        self.engine = world.engine
        self.chain = chain(side)
        self.lower, self.upper = self.engine.joint_limits(self.chain)
        self.tool = tool_link(side)
        self.fingers = pads(side)
        self.hand_links = hand_links(side)
        self.q_cmd = self.measured()
        self.free = False  # in free space: kinematic, no physics steps (``free_space``)
        self.free_when: Callable[[], bool] | None = None  # ``free_once``'s condition
        self._kept = False  # left free space near an object: stepped to the context's end
        self.touches: list[Touch] = []
        self._steps = 0
        self._last_touch = 0  # world step of the last logged touch

    def measured(self) -> np.ndarray:
        """Angles (rad) of the torso + arm chain."""
        return self.engine.positions(self.chain)

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return self.engine.link_pose(self.tool)

    def command_pose(self) -> tuple[np.ndarray, tuple]:
        """Where the tool is commanded to be: the kinematics at the commanded angles."""
        return self.world.reach.tool(self.side, self.q_cmd)

    def _servo(self, target: np.ndarray, orn) -> None:
        q, _, _ = self.world.reach.step(self.side, self.q_cmd, target, orn)
        self.command(q)

    def tick(self, target: np.ndarray | None = None, orn=None) -> None:
        """One physics step; the IK servo every CONTROL_EVERY steps, a sample every SAMPLE_EVERY."""
        if self._steps % CONTROL_EVERY == 0:
            if self.free and not self.clear():
                self.free, self._kept = False, True  # near an object: the physics from here
            elif self.free_when is not None and not self.free and not self._kept:
                if self.free_when() and self.clear():
                    self.free = True  # from here on kinematic: the joints go where commanded
                    self._put(self.chain, self.q_cmd.tolist())
            if target is not None:
                self._servo(target, orn)
        if self.free:
            self.world.advance()
        else:
            self.world.step()
        self._steps += 1
        if self._steps % SAMPLE_EVERY == 0 and self.on_sample is not None:
            self.on_sample()

    def move(
        self,
        goal,
        orn,
        speed: float = 0.25,
        stop_on_touch: int | None = None,
        timeout: float = 4.0,
        tolerance: float = 0.004,
    ) -> tuple[float, bool]:
        """Move the tool point in a straight line to ``goal`` at ``speed`` m/s.

        stop_on_touch: an object's id; the move stops when the hand touches it.
        tolerance: the move ends once the tool is this close to the goal (m).
        Returns (remaining distance to the goal in m, whether it stopped on touch).
        """
        goal = np.asarray(goal, dtype=float)
        start, _ = self.command_pose()
        length = float(np.linalg.norm(goal - start))
        duration = length / speed
        s0, limit = self.world.steps, round(min(duration + 0.5, timeout) / DT)
        while self.world.steps - s0 < limit:
            elapsed = (self.world.steps - s0) * DT
            frac = min(1.0, elapsed / duration) if duration > 0 else 1.0
            self.tick(start + frac * (goal - start), orn)
            if stop_on_touch is not None and self.touching(stop_on_touch):
                self.command(self.measured())  # stop where the hand is, not press on
                return float(np.linalg.norm(goal - self.tool_pose()[0])), True
            if frac >= 1.0 and np.linalg.norm(goal - self.tool_pose()[0]) < tolerance:
                break
        return float(np.linalg.norm(goal - self.tool_pose()[0])), False

    def ready(self, seconds: float = 0.5) -> None:
        """Raise the hand to READY_TOOL (fingers down): where a ``move`` toward a target
        starts (the simulator's ``reach``)."""
        x, y, z = READY_TOOL
        target = np.array([x, y if self.side == "r" else -y, z])
        for _ in range(int(round(seconds / DT))):
            self.tick(target, FINGERS_DOWN)

    def posture(self, q, speed: float = JOINT_SPEED) -> None:
        """Move every joint in a straight line of angles to ``q`` (rad), the fastest at
        ``speed`` rad/s (at least 0.2 s)."""
        start, goal = self.q_cmd.copy(), np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
        steps = max(int(round(0.2 / DT)), int(np.ceil(np.abs(goal - start).max() / speed / DT)))
        for k in range(steps):
            if k % CONTROL_EVERY == 0:
                self.command(start + min(1.0, (k + CONTROL_EVERY) / steps) * (goal - start))
            self.tick()
        self.command(goal)

    def follow(self, line: Line, speed: float, stop_on_touch: int | None = None) -> int:
        """Carry out a planned line at ``speed`` m/s of the hand: the commanded angles run
        through the line's waypoints, interpolated at 60 Hz. Returns how many waypoints
        were passed: fewer than the line has when the hand touched object ``stop_on_touch``
        (the joints then stop where they are)."""
        q, point = self.q_cmd.copy(), self.command_pose()[0]
        for index, (q_next, p_next) in enumerate(zip(line.qs, line.points, strict=True)):
            steps = max(CONTROL_EVERY, int(round(np.linalg.norm(p_next - point) / speed / DT)))
            for k in range(steps):
                if k % CONTROL_EVERY == 0:
                    self.command(q + min(1.0, (k + CONTROL_EVERY) / steps) * (q_next - q))
                self.tick()
                if stop_on_touch is not None and self.touching(stop_on_touch):
                    self.command(self.measured())
                    return index
            q, point = q_next, p_next
        self.command(q)
        return len(line.qs)

    def park(self) -> None:
        """To the parked posture: the hand raised high beside the body (``sim.reach.PARK``)."""
        self.posture(self.world.reach.park(self.side))

    def command(self, q) -> None:
        """Set the torso + arm position targets to ``q`` (rad), clipped to the joint limits
        (in free space the joints are put there at once)."""
        self.q_cmd = np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
        self.engine.drive(self.chain, self.q_cmd.tolist(), 80.0)
        if self.free:
            self._put(self.chain, self.q_cmd.tolist())

    def _put(self, joints: list[str], angles: list[float]) -> None:
        """Set joints to angles (rad, or m for the pads), at rest."""
        self.engine.put(joints, angles)

    def clear(self) -> bool:
        """Whether no part of the robot is within ``PROXIMITY`` of any object."""
        for b in self.world.bodies.values():
            if self.engine.near(b.handle, PROXIMITY):
                return False
        return True

    @contextlib.contextmanager
    def free_space(self, free: bool = True) -> Iterator[None]:
        """Within: when ``free``, the world is at rest (``World.resting``) and the robot is
        clear of every object, the arm moves kinematically and the world is not stepped
        (the module's docstring) until the robot comes within ``PROXIMITY`` of an object:
        from there on the physics is stepped again, so that whatever the arm would touch,
        it touches."""
        self.free = free and self.world.resting() and self.clear()
        if self.free:
            self._put(self.chain, self.q_cmd.tolist())
        try:
            yield
        finally:
            self.free, self._kept = False, False

    @contextlib.contextmanager
    def free_once(self, when: Callable[[], bool]) -> Iterator[None]:
        """Within: the arm moves with the physics until ``when()`` holds at a control
        update (e.g. the object at rest and let go of) with the robot clear of every
        object, kinematically from then on (``free_space``)."""
        self.free_when = when
        try:
            yield
        finally:
            self.free_when = None
            self.free, self._kept = False, False

    def hold(self, seconds: float) -> None:
        """Keep the joints where they are for ``seconds`` of sim time."""
        for _ in range(int(round(seconds / DT))):
            self.tick()

    def grip(self, close: bool, seconds: float = 0.5, force: float = 15.0) -> None:
        target = HAND_APERTURE / 2 if close else 0.0
        self.engine.drive(self.fingers, [target, target], force)
        if self.free:  # nothing between the pads: they close (or open) all the way
            self._put(self.fingers, [target, target])
        self.hold(seconds)

    def aperture(self) -> float:
        return HAND_APERTURE - float(self.engine.positions(self.fingers).sum())

    def contact_force(self, oid: int) -> dict[str, float]:
        """Summed normal force (N) of each hand link in contact with object ``oid``.

        A link in contact appears even at 0 N: pybullet's solver reports no force at some
        steps of a sliding contact, while the skin still touches.
        """
        handle = self.world.get(oid).handle
        return self.engine.hand_contacts(handle, self.hand_links, TOUCH_GAP)

    def touching(self, oid: int) -> bool:
        """Touch sensing: a hand link in contact with object ``oid`` (pressing or sliding on it,
        thesis 3.1.2's tactile feedback); logs a Touch event with the force."""
        forces = self.contact_force(oid)
        total = sum(forces.values())
        if forces:
            link = max(forces, key=forces.get)
            if not self.touches or self.world.steps - self._last_touch > round(0.1 / DT):
                self.touches.append(Touch(self.world.time, link, total))
                self._last_touch = self.world.steps
            return True
        return False
