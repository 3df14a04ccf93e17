"""Plans with a tool on goals beyond the hand's reach that a tool reaches by construction.

    afford up && python benchmarks/bench_tool_plan.py [--goals 20] [--seed 0]

Needs a stack with learned models and a trained tool predictor (the main job's). Each goal is
made by the robot itself, as ``bench_plan_success.py`` makes its goals: a seeded uniform
placement (``sim.uniform``) that no hand behavior reaches (``reachable`` false), the tools
standing at the table's edges (``TOOLS``), then 1-2 seeded random tool pushes, each with a
seeded tool of those, run in the simulator; the object's true end position is the goal (kept
only when it lies more than the tolerance, 6 cm, from the start and the object is still on
the table and upright). So a sequence of tool pushes reaches every goal: that sequence is the
oracle, allowed every tool on the table. Then the object is put back where it started, the
tools where they stand, and the planner executes the goal three ways: by the hand's six
behaviors only; with the robot choosing what to hold (``choose_tool``); and with the tool the
goal was made with offered (the first one, when two were used). Success: the perceived final
position within the tolerance on each axis. Prints a line per goal and each way's success
count with its 95 % Wilson interval.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.experiment.demo import plan_summary, refused, summary_line  # noqa: E402
from afford.experiment.novel import calibrated_worker  # noqa: E402
from afford.stack.launcher import LauncherConfig  # noqa: E402
from bus_schema.errors import RpcError  # noqa: E402
from bus_schema.planner import PositionGoal  # noqa: E402
from core.tool_relations import PUSHES  # noqa: E402  (the sticks': a hook pulls)
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from services.common.config import load_config  # noqa: E402

TOLERANCE = 0.06
#: the tools on the table (name, x, y, yaw): the tool run's spot and the opposite edge
TOOLS = (("cylinder-pole", -0.20, 0.36, 0.0), ("box-long", -0.20, -0.36, 0.0))
WAYS = ("hand", "choosing", "the goal's tool")


def table(bus, name: str, x: float, y: float, yaw: float) -> tuple[int, list[int]]:
    """A fresh table: the object at (x, y, yaw) and the tools at their spots; (object id,
    tool ids in ``TOOLS`` order)."""
    bus.sim.reset(seed=0)
    bus.perception.reset_tracks()
    oid = bus.sim.spawn(name=name, x=x, y=y, yaw=yaw).object.id
    tools = [bus.sim.spawn(name=n, x=tx, y=ty, yaw=tyaw).object.id for n, tx, ty, tyaw in TOOLS]
    bus.sim.settle(max_time=2.0)
    return oid, tools


def pose(bus, oid: int):
    obj = next(o for o in bus.sim.objects().objects if o.id == oid)
    return obj.on_table, np.array(obj.pose.pos[:2])


def make_goal(bus, entry, rng):
    """(the tool pushes run with their tools' indices, goal position) or None."""
    oid, tools = table(bus, entry.name, entry.x, entry.y, entry.yaw)
    _, start = pose(bus, oid)
    made = []
    for _ in range(int(rng.integers(1, 3))):
        behavior, k = str(rng.choice(PUSHES)), int(rng.integers(len(TOOLS)))
        effect = bus.sim.tool_act(behavior=behavior, object=oid, tool=tools[k], timeout=120).effect
        bus.sim.settle(max_time=2.0)
        made.append((behavior, k))
        if effect in ("knocked", "disappeared"):
            return None
    on_table, end = pose(bus, oid)
    if not on_table or np.linalg.norm(end - start) <= TOLERANCE:
        return None
    return made, end


def attempt(session, robot, bus, entry, goal, way: str, tool_index: int):
    oid, tools = table(bus, entry.name, entry.x, entry.y, entry.yaw)
    target = PositionGoal(x=float(goal[0]), y=float(goal[1]), tolerance=TOLERANCE)
    offer = {"choose_tool": way == "choosing", "tool": 0}
    if way == "the goal's tool":
        offer["tool"] = tools[tool_index]
    try:
        return Client(session, robot).planner.execute(
            object=oid, goal=target, max_replans=3, timeout=900, **offer
        )
    except RpcError as exc:
        return refused(exc)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--goals", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = load_config(LauncherConfig, "launcher")
    session = open_session(config.router)
    try:
        instance = calibrated_worker(session, config)
        robot = config.robot
        bus = Client(session, robot, instance)
        tool_names = {n for n, *_ in TOOLS}
        far = [
            p for p in bus.sim.placements(seed=0, uniform=True, timeout=900).placements
            if not p.reachable and p.name not in tool_names
        ]  # fmt: skip
        rng = np.random.default_rng(args.seed)
        replies = {way: [] for way in WAYS}
        made_goals, tries = 0, 0
        while made_goals < args.goals and tries < 20 * args.goals:
            tries += 1
            entry = far[int(rng.integers(len(far)))]
            made = make_goal(bus, entry, rng)
            if made is None:
                continue
            made_goals += 1
            pushes, goal = made
            line = []
            for way in WAYS:
                reply = attempt(session, robot, bus, entry, goal, way, pushes[0][1])
                replies[way].append(reply)
                steps = " -> ".join(s.behavior for s in reply.steps) or "no step"
                held = f", tool {reply.tool}" if reply.tool else ""
                line.append(f"{way}: {steps}{held}; {'reached' if reply.success else 'failed'}")
            said = "+".join(f"{b} ({TOOLS[k][0]})" for b, k in pushes)
            print(f"goal {made_goals:>2} {entry.name:<20} made by {said}: " + " | ".join(line),
                  flush=True)  # fmt: skip
        for way in WAYS:
            summary = plan_summary(f"tool_goals_{way.replace(' ', '_')}", replies[way], made_goals)
            print(summary_line(summary))
            print(f"{summary.name}_failures {summary.failures}")
        print(f"goals made: {made_goals} in {tries} tries")
    finally:
        close_session(session, config.close_timeout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
