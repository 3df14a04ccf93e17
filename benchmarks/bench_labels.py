"""How repeatable is the tutor's label? The ceiling on Table 4.1's accuracy.

    python benchmarks/bench_labels.py [--placements 60] [--seed 1] [--directions 1|4]
                                      [--uniform] [--tools] [--json PATH]
                                      [--engine pybullet|mujoco]

For a seeded sample of the experiment's placements, every behavior is run in the bare
simulator (no Kinect) at the placement and with the object nudged by about perception's
pose error: 5 mm in x and -y and 0.05 rad (``--directions 1``, the default), or 5 mm and
0.05 rad each way along x and along y (``--directions 4``: the label must survive all
four). A learner that sees the object only through perception cannot do better, on average,
than the share of placements whose label survives. ``--uniform`` samples the placements
of the uniform set instead (``sim.uniform``: drawn uniformly over the table in front of
the robot, no workspace margins, the placements of `afford collect --uniform`): how much
the margins matter. Prints that share per behavior, the label counts, the flips and the
wall time; ``--json`` also writes them (the report shows them beside Table 4.1).

The same runs give the adverbs' ceiling (``core.motion``): for the pushes and the pull,
among the placements where the behavior and every nudge moved the object, the share whose
adverb of each pair (near/far, sliding/rolling, smoothly/jerkily) every nudge kept.

``--tools``: the tool pushes' ceiling too (``sim.tool``): of a seeded sample of the tool
run's placements (``afford collect --tools --full``: the uniform set, ``sim.uniform``), each
tool push with the tool that run gives it, the tool standing where the run stands it,
nudged the same way; the share whose label survives, per tool push (JSON key ``tools``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.experiment.collector import PULL, TOOL_SPOT, hook_spot, plan_tools  # noqa: E402
from afford.report import inputs  # noqa: E402
from afford.report.inputs import LabelRepeatability, ToolRepeatability  # noqa: E402
from bus_schema.sim import BEHAVIORS, PlacementEntry  # noqa: E402
from core import motion  # noqa: E402
from sim import uniform  # noqa: E402
from sim.engine import ENGINES  # noqa: E402
from sim.interaction import perform_with  # noqa: E402
from sim.objects import EXTRAS, load_catalogue  # noqa: E402
from sim.placements import Placement, placements  # noqa: E402
from sim.survey import interaction  # noqa: E402
from sim.tool import TOOL_BEHAVIORS, is_hook, is_tool  # noqa: E402
from sim.world import World  # noqa: E402

NUDGES = {
    1: [(0.005, -0.005, 0.05)],  # m, m, rad
    4: [(0.005, 0.0, 0.05), (-0.005, 0.0, -0.05), (0.0, 0.005, 0.05), (0.0, -0.005, -0.05)],
}


def sample(args, catalogue) -> list[Placement]:
    """``args.placements`` of the experiment's placements (seeded), or with ``--uniform``
    of the uniform set's (``sim.uniform``, the placements of `afford collect --uniform`)."""
    rng = np.random.default_rng(args.seed)
    every = uniform.placements(catalogue, 0) if args.uniform else placements(catalogue, 0)
    return [every[k] for k in rng.choice(len(every), args.placements, replace=False)]


def tool_push(world: World, spec, tool, x: float, y: float, yaw: float, behavior: str) -> str:
    """Reset, place the object and the tool (at ``TOOL_SPOT``; a hook at ``hook_spot``),
    settle, push (or pull) with the tool, settle: the tutor's label."""
    world.reset(0)
    oid = world.spawn(spec, x, y, yaw)
    held = world.spawn(tool, *(hook_spot(y) if behavior == PULL else TOOL_SPOT))
    world.settle(2.0)
    return perform_with(world, oid, held, behavior).label


def tool_repeatability(args, catalogue, world: World) -> dict:
    """The tool pushes' label repeatability (module docstring): share (%) per tool push,
    label counts and the flips."""
    every = uniform.placements(catalogue, 0)  # the tool run's (afford collect --tools --full)
    rng = np.random.default_rng(args.seed)
    chosen = [
        every[k]
        for k in sorted(rng.choice(len(every), min(args.placements, len(every)), replace=False))
    ]
    tools = sorted(n for n, s in catalogue.items() if is_tool(s))
    extras = load_catalogue(EXTRAS)
    hooks = sorted(n for n, s in extras.items() if is_hook(s))  # the pulls: the tool run's
    rows = [PlacementEntry(**dataclasses.asdict(p)) for p in chosen]
    same, labels, flips = Counter(), {b: Counter() for b in TOOL_BEHAVIORS}, Counter()
    for task in plan_tools(rows, tools, 0, hooks):
        spec, tool = catalogue[task.object], {**catalogue, **extras}[task.tool]
        a = tool_push(world, spec, tool, task.x, task.y, task.yaw, task.behavior)
        others = [
            tool_push(world, spec, tool, task.x + dx, task.y + dy, task.yaw + dyaw, task.behavior)
            for dx, dy, dyaw in NUDGES[args.directions]
        ]
        same[task.behavior] += all(b == a for b in others)
        labels[task.behavior][a] += 1
        for b in others:
            if b != a:
                flips[(task.behavior, task.object, task.tool, *sorted((a, b)))] += 1
    n = len(chosen)
    return ToolRepeatability(
        placements=n,
        repeatability={b: 100 * same[b] / n for b in TOOL_BEHAVIORS},
        labels={b: dict(labels[b]) for b in TOOL_BEHAVIORS},
        flips=[[*k, v] for k, v in flips.most_common()],
    )


def _print_tools(tools: ToolRepeatability | None, n: int, directions: int) -> int:
    """The tool pushes' figures, printed; the interactions of the whole run."""
    if tools is not None:
        for behavior, share in tools.repeatability.items():
            counts = " ".join(f"{k}:{v}" for k, v in Counter(tools.labels[behavior]).most_common())
            print(f"label_repeatability_{behavior} {share:.1f} % ({counts})")
        for flip in tools.flips[:8]:
            print("flip " + " ".join(str(v) for v in flip))
    interactions = n * len(BEHAVIORS) * (1 + len(NUDGES[directions]))
    if tools is not None:
        interactions += tools.placements * len(TOOL_BEHAVIORS) * (1 + len(NUDGES[directions]))
    return interactions


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--placements", type=int, default=60)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--directions", type=int, choices=sorted(NUDGES), default=1)
    parser.add_argument("--uniform", action="store_true", help="no workspace margins")
    parser.add_argument("--tools", action="store_true", help="the tool pushes' ceiling too")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--engine", choices=ENGINES, default=None, help="the physics engine")
    args = parser.parse_args()
    catalogue = load_catalogue()
    chosen = sample(args, catalogue)
    world = World(seed=0, engine=args.engine)
    print(f"engine {world.engine.name}")
    same = {b: 0 for b in BEHAVIORS}
    labels = {b: Counter() for b in BEHAVIORS}
    flips = Counter()
    kept = {b: Counter() for b in motion.MOVING}  # pair -> placements whose adverb held
    moved = Counter()  # behavior -> placements moved by it and by every nudge
    started = time.perf_counter()
    for p in chosen:
        spec = catalogue[p.name]
        radius = spec.extents[2] / 2
        for behavior in BEHAVIORS:
            a, result, _ = interaction(world, spec, p.x, p.y, behavior, 0, p.yaw)
            nudged = [
                interaction(world, spec, p.x + dx, p.y + dy, behavior, 0, p.yaw + dyaw)
                for dx, dy, dyaw in NUDGES[args.directions]
            ]
            others = [b for b, _, _ in nudged]
            same[behavior] += all(b == a for b in others)
            runs = [(a, result), *((b, r) for b, r, _ in nudged)]
            if behavior in motion.MOVING and radius > 0 and all(x in motion.MOVES for x, _ in runs):
                said = [motion.adverbs(motion.motion(r.samples), radius) for _, r in runs]
                moved[behavior] += 1
                for pair in motion.PAIRS:
                    kept[behavior][pair] += all(w[pair] == said[0][pair] for w in said)
            labels[behavior][a] += 1
            for b in others:
                if b != a:
                    flips[(behavior, p.name, *sorted((a, b)))] += 1
    tools = tool_repeatability(args, catalogue, world) if args.tools else None
    wall = time.perf_counter() - started
    world.close()
    n = len(chosen)
    shares = {b: 100 * same[b] / n for b in BEHAVIORS}
    for behavior in BEHAVIORS:
        counts = " ".join(f"{k}:{v}" for k, v in labels[behavior].most_common())
        print(f"label_repeatability_{behavior} {shares[behavior]:.1f} % ({counts})")
    mean = sum(shares.values()) / len(shares)
    print(f"label_repeatability_mean {mean:.1f} %")
    for (behavior, name, a, b), k in flips.most_common(12):
        print(f"flip {behavior} {name} {a}<->{b} {k}")
    adverbs = {
        b: {pair: 100 * kept[b][pair] / moved[b] for pair in motion.PAIRS}
        for b in motion.MOVING
        if moved[b]
    }
    for behavior, shares_of in adverbs.items():
        for pair, share in shares_of.items():
            print(f"adverb_repeatability_{behavior}_{pair} {share:.1f} % (of {moved[behavior]})")
    interactions = _print_tools(tools, n, args.directions)
    print(f"wall {wall:.0f} s for {interactions} interactions ({interactions / wall:.1f}/s)")
    if args.json:
        doc = LabelRepeatability(
            placements=n,
            seed=args.seed,
            directions=args.directions,
            uniform=args.uniform,
            repeatability=shares,
            labels={b: dict(labels[b]) for b in BEHAVIORS},
            flips=[[*k, v] for k, v in flips.most_common()],
            adverbs=adverbs,
            adverbs_moved=dict(moved),
            tools=tools,
        )
        inputs.write(args.json, doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
