"""Placements with no margins (``afford collect --uniform``): the same number as the
thesis's set (413, spread over the objects as ``sim.placements`` spreads them), each drawn
uniformly over the table in front of the robot (``UNIFORM_X`` x ``UNIFORM_Y``; the whole
footprint on the table and behind ``BODY_X``, off the robot's body), with no check that a
behavior's reach is the same a few millimetres away. Table 4.1 measured on them says how
much of it the margins of the shipped set carry. ``reachable``: whether any behavior's
dry-run plan acts there (``sim.placements._pattern``). Computed when asked for (a fraction
of a second each); nothing read from a label or a score.

(Its own module: ``sim/placements.py`` is in the shipped set's fingerprint.)
"""

from __future__ import annotations

import math

import numpy as np

from bus_schema.sim import TABLE_X
from sim.objects import ObjectSpec
from sim.placements import TOTAL, Placement, _jobs, _pattern

UNIFORM_X = (-0.63, -0.12)  # m: the table in front of the robot, far end to near the body
UNIFORM_Y = (-0.30, 0.30)
BODY_X = -0.10  # m: a footprint stays behind this (the chest and the arms' home)


def placement(world, spec: ObjectSpec, seed: int, number: int, index: int) -> Placement:
    """The ``index``-th uniform placement of ``spec``, the ``number``-th of the set: its
    own random stream (seed, number, 1: not the margin set's)."""
    rng = np.random.default_rng([seed, number, 1])
    diagonal = math.hypot(*spec.extents[:2]) / 2 if spec.extents[0] > 0 else 0.1
    lo_x = max(UNIFORM_X[0], TABLE_X[0] + 0.01 + diagonal)
    hi_x = min(UNIFORM_X[1], BODY_X - diagonal)
    x = round(float(rng.uniform(lo_x, hi_x)), 4)
    y = round(float(rng.uniform(*UNIFORM_Y)), 4)
    yaw = round(float(rng.uniform(-np.pi / 2, np.pi / 2)), 4)
    reachable = any(hand for hand, _ in _pattern(world, spec, x, y, yaw))
    return Placement(spec.name, index, x, y, yaw, reachable)


def placements(catalogue: dict[str, ObjectSpec], seed: int = 0, total: int = TOTAL):
    """``total`` uniform placements, in ``sim.placements``' order of objects."""
    from sim.world import World

    world = World(seed=0)
    try:
        return [placement(world, *job) for job in _jobs(catalogue, seed, total)]
    finally:
        world.close()
