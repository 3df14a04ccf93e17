"""The robot's map of where its fist can hold a tool: its body schema for tool use.

For each hand, on a grid of points over the table at the heights a stick is pushed at: whether
the arm's inverse kinematics (``sim.reach``, from the READY posture, no objects) puts the fist
there fingers down, the stick pointing forward, within the tolerances a tool push keeps
(``POSITION_TOLERANCE``; ``sim.tool.TOOL_TURN``): a hold; and, for each tool push's
direction, whether the fist then follows the shortest push the robot starts (``PUSH_LENGTH``)
within them, every waypoint: a push. What is stored is each map's signed distance (m) of every
grid point from the edge of its region (positive inside), so that a learner reads how far
inside or outside its reach a hold or a push is (``core.tool_relations``).

This is what the robot knows of its own arm, as a robot learns it by moving its arm (motor
babbling); it says nothing of any object. The map is computed once on the kinematic copy and
shipped (``core/assets/tool_reach.npz``): ``python -m sim.body_schema`` rewrites it (about a
few minutes, a process per hand), and ``tests/unit/test_tool_relations.py`` checks points of it
against fresh solves.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import sys
from pathlib import Path

import numpy as np
from scipy.ndimage import distance_transform_edt

from core.tool_relations import DIRECTIONS, REACH_GRID, REACH_MAP
from sim.arm import FINGERS_DOWN
from sim.reach import POSITION_TOLERANCE, ReachModel
from sim.tool import TOOL_TURN
from sim.world import TABLE_TOP, World

PUSH_LENGTH = REACH_GRID["push_length"]


def reach_kinds(reach: ReachModel, side: str, point) -> list[bool]:
    """Whether the fist of hand ``side`` holds a tool at ``point`` (robot frame, m), then
    whether it pushes it ``PUSH_LENGTH`` from there along each of ``REACH_GRID["pushes"]``."""
    start = reach.solve(side, point, FINGERS_DOWN)
    if not start.reached(TOOL_TURN, POSITION_TOLERANCE):
        return [False] * (1 + len(REACH_GRID["pushes"]))
    out = [True]
    for behavior in REACH_GRID["pushes"]:
        d = np.array([*DIRECTIONS[behavior], 0.0])
        line = reach.line(side, start.q, np.asarray(point) + PUSH_LENGTH * d, FINGERS_DOWN)
        kept = zip(line.errors, line.turns, strict=True)
        out.append(all(e < POSITION_TOLERANCE and t < TOOL_TURN for e, t in kept))
    return out


def signed_distance(inside: np.ndarray, step: float) -> np.ndarray:
    """Per grid cell, its distance (m) to the nearest cell of the other kind: positive for a
    reachable cell, negative for one out of reach."""
    if inside.all() or not inside.any():
        raise ValueError("a reach map needs cells both in and out of reach")
    return step * (distance_transform_edt(inside) - distance_transform_edt(~inside))


def hand_map(side: str) -> np.ndarray:
    """One hand's maps (kind x height x X x Y, signed distances), on a world of its own."""
    g = REACH_GRID
    xs, ys = np.arange(*g["x"]), np.arange(*g["y"])
    world = World(seed=0)
    try:
        kinds = np.array(
            [
                [[reach_kinds(world.reach, side, (x, y, TABLE_TOP + h)) for y in ys] for x in xs]
                for h in g["heights"]
            ]
        )  # height x X x Y x kind
    finally:
        world.close()
    return np.stack([signed_distance(kinds[..., k], g["step"]) for k in range(kinds.shape[-1])])


def compute(progress=None) -> dict[str, np.ndarray]:
    """The map's arrays: ``xs``, ``ys``, ``heights`` (above the table), and ``sd`` (hand x
    kind x height x X x Y; hands in ``REACH_GRID["hands"]`` order, kinds the hold then each
    push of ``REACH_GRID["pushes"]``), a process per hand."""
    g = REACH_GRID
    spawn = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(len(g["hands"]), mp_context=spawn) as pool:
        maps = list(pool.map(hand_map, g["hands"]))
    if progress:
        for side, m in zip(g["hands"], maps, strict=True):
            share = ", ".join(f"{(k > 0).mean():.0%}" for k in m)
            progress(f"hand {side}: in reach, hold then pushes: {share} of the grid")
    return {
        "xs": np.arange(*g["x"]),
        "ys": np.arange(*g["y"]),
        "heights": np.array(g["heights"]),
        "sd": np.stack(maps).astype(np.float32),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REACH_MAP, help="where to write the map")
    args = parser.parse_args(argv)
    arrays = compute(lambda line: print(line, flush=True))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.out, **arrays)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
