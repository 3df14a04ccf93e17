"""``afford demo --tools N``: does offering the planner a tool reach goals the hand cannot?

Thesis 5.1's tool sentences, as a benchmark: N seeded trials, each a catalogue object at
the table's far end (beyond the arms' reach: x in ``FAR_X``) with the pole standing where
the tool run stands its tools (``afford.experiment.collector.TOOL_SPOT``), and the goal
that it move left, or right (an effect goal: reached when the observed effect is
categorised so), a second tool (``OTHER``) standing at the table's left edge. Each trial is
executed three times from the same fresh table: by the hand's six behaviors only, with the
pole offered (the planner then takes, for each effect, whichever of the six behaviors and
the tool pushes its predictors give the likelier), and with the robot choosing what to hold
(``choose_tool``: the hand, the pole or the other, by its plans' predictions).
Prints a line per trial and the two success rates with their 95 % Wilson intervals;
writes ``<data dir>/tool_plan.json`` (the report shows it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import zenoh

from afford.experiment.collector import TOOL_SPOT
from afford.experiment.demo import line_of, plan_summary, refused, summary_line
from afford.experiment.novel import calibrated_worker
from afford.report import inputs
from afford.report.inputs import ToolPlanFigures
from bus_schema.errors import RpcError
from bus_schema.planner import EffectGoal, ExecuteReply
from services.common.client import Client

TOOL = "cylinder-pole"  # the longest thin tool: 20 cm
OTHER = ("box-long", -0.20, -0.36, 0.0)  # a second tool on the table, at its left edge
MODES = {"hand": "", "with the pole": "pole", "choosing": "choose"}
FAR_X = (-0.60, -0.53)  # m: beyond the arms' reach (the placements' far end is -0.63..-0.55)
FAR_Y = (-0.10, 0.10)
GOALS = ("moved-left", "moved-right")


def tool_trials(names: list[str], n: int, seed: int) -> list[tuple[str, tuple, str]]:
    """``n`` seeded (object, far start, goal effect)."""
    rng = np.random.default_rng(seed)
    return [
        (
            str(rng.choice(names)),
            (float(rng.uniform(*FAR_X)), float(rng.uniform(*FAR_Y))),
            str(rng.choice(GOALS)),
        )
        for _ in range(n)
    ]


def _trial(session, robot, instance, name, start, effect, mode: str) -> ExecuteReply:
    bus = Client(session, robot, instance)
    bus.sim.reset(seed=0)
    bus.perception.reset_tracks()
    oid = bus.sim.spawn(name=name, x=start[0], y=start[1]).object.id
    tool = bus.sim.spawn(name=TOOL, x=TOOL_SPOT[0], y=TOOL_SPOT[1], yaw=TOOL_SPOT[2]).object.id
    bus.sim.spawn(name=OTHER[0], x=OTHER[1], y=OTHER[2], yaw=OTHER[3])
    bus.sim.settle(max_time=2.0)
    goal = EffectGoal(effect=effect)
    try:
        reply = Client(session, robot).planner.execute(
            object=oid, goal=goal, tool=tool if mode == "pole" else 0,
            choose_tool=mode == "choose", max_replans=2, timeout=900,
        )  # fmt: skip
        return reply
    except RpcError as exc:
        return refused(exc)


def cmd_demo_tools(session: zenoh.Session, config, n: int, seed: int) -> int:
    robot, instance = config.robot, calibrated_worker(session, config)
    catalogue = Client(session, robot, instance).sim.catalogue().objects
    names = [o.name for o in catalogue if o.name not in (TOOL, OTHER[0])]
    trials = tool_trials(names, n, seed)
    replies: dict[str, list[ExecuteReply]] = {label: [] for label in MODES}
    for k, (name, start, effect) in enumerate(trials):
        for label, mode in MODES.items():
            reply = _trial(session, robot, instance, name, start, effect, mode)
            replies[label].append(reply)
            held = f" (tool: object {reply.tool})" if reply.tool else ""
            print(f"trial {k + 1:>2} {name:<20} {effect:<11} {label}: {line_of(reply)}{held}",
                  flush=True)  # fmt: skip
    summaries = [plan_summary(label, r, n) for label, r in replies.items()]
    for s in summaries:
        print(f"tool_plan {summary_line(s)}")
    tool_steps = sum(
        s.behavior.startswith("tool-") for r in replies["with the pole"] for s in r.steps
    )
    print(f"tool pushes among the steps with the pole offered: {tool_steps}")
    path = Path(config.data_dir) / "tool_plan.json"
    doc = ToolPlanFigures(
        trials=n, seed=seed, tool=TOOL, summaries=summaries, tool_steps=tool_steps
    )
    inputs.write(path, doc)
    print(f"written to {path}")
    return 0
