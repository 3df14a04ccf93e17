"""One interaction as the experiment runs it (thesis 3.2): act, let the object come to rest,
and have the tutor label the effect from the poses before and after."""

from __future__ import annotations

import dataclasses

import numpy as np

from sim import tutor
from sim.behaviors import Result, act
from sim.tool import act_with
from sim.world import World


@dataclasses.dataclass
class Outcome:
    """The tutor's label, the behavior's Result, and the object's pose (position in m,
    quaternion x, y, z, w; robot frame) before and after."""

    label: str
    result: Result
    before: tuple[np.ndarray, np.ndarray]
    after: tuple[np.ndarray, np.ndarray]

    @property
    def moved(self) -> np.ndarray:
        """Displacement of the object's centre (m)."""
        return self.after[0] - self.before[0]


def perform(
    world: World, oid: int, behavior: str, hand: str | None = None, on_sample=None
) -> Outcome:
    """Run ``behavior`` on object ``oid``, settle (a grasped object stays in the hand) and
    label the effect."""
    spec = world.get(oid).spec
    before = world.pose(oid)
    result = act(world, oid, behavior, hand, on_sample)
    grasp = "grasp" in behavior
    if not grasp:
        world.settle(1.0)
    after = world.pose(oid)
    is_ball, in_hand = spec.shape == "sphere", result.closed_on_object
    label = tutor.label(*before, *after, is_ball=is_ball, grasp=grasp, in_hand=in_hand)
    return Outcome(label, result, before, after)


def perform_with(world: World, oid: int, tool: int, behavior: str, on_sample=None) -> Outcome:
    """Push object ``oid`` with object ``tool`` (``sim.tool``), settle and label the
    object's effect as the hand's pushes are labelled."""
    spec = world.get(oid).spec
    before = world.pose(oid)
    result = act_with(world, oid, tool, behavior, on_sample)
    world.settle(1.0)
    after = world.pose(oid)
    label = tutor.label(*before, *after, is_ball=spec.shape == "sphere", grasp=False, in_hand=False)
    return Outcome(label, result, before, after)
