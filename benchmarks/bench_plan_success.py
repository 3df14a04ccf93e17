"""Plan success on goals reachable by construction (thesis 3.6, 4.4), over the bus.

    afford up && python benchmarks/bench_plan_success.py [--goals 50] [--seed 0]

Needs a stack with learned models (`afford collect --full && afford learn`). Each goal is
made by the robot itself: a seeded placement of the experiment (one an arm reaches), 1-3
seeded random pushes or pulls run in the simulator, and the object's true end position is
the goal (kept only when it lies more than the tolerance, 6 cm, from the start and the
object is still on the table). Then the object is put back where it started and the
planner executes the goal with each distance (d_mm, d_pm, d_e; the same goals for all),
re-planning from what perception sees. Success: the perceived final position within the
tolerance on each axis (the planner's own test: a 12 cm square around the goal).
Ablations, with d_mm: open loop (the first plan run to its end, no re-plan);
each step judged by the observed effect's category (the thesis's check) instead of where
the object went; each step judged by the tutor's true label (an oracle: what the step
check costs when perception and the categories are set aside).
Prints, per run, the success count with its 95 % Wilson interval, the steps and re-plans
per success, the failure reasons, and how often the planned effect, the tutor's label and
the observed effect's category agree over the executed steps, as ``name value`` lines.

``--uniform N``: also N goals drawn as `afford demo --goals` draws them (a start in front of
the robot, the goal 10-25 cm away in a uniform direction: not all reachable), reported
apart, beside an oracle: an exhaustive search over every sequence of up to 3 of the four
moves in the simulator itself, from the true poses, no perception and no learned model,
each state made again by putting the object where the last move left it (upright; a move
that knocks it over or off the table ends that branch; states within 1 cm merged). Its
count bounds what plans of up to 3 moves can reach (up to the states' remaking and the
planner's success being judged on perceived positions); what it reaches and the planner
does not is the planner's to win.
"""

from __future__ import annotations

import argparse
import collections
import datetime
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.experiment.demo import (  # noqa: E402
    DISTANCES,
    execute,
    place_alone,
    plan_summary,
    random_trials,
    summary_line,
)
from afford.experiment.novel import calibrated_worker  # noqa: E402
from afford.report import inputs  # noqa: E402
from afford.report.inputs import PlanSuccess, UniformGoals  # noqa: E402
from afford.stack.launcher import LauncherConfig  # noqa: E402
from bus_schema.planner import ExecuteReply  # noqa: E402
from bus_schema.sim import ObjectInfo, PlacementEntry  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from services.common.config import load_config  # noqa: E402

MOVES = ("push-left", "push-right", "push-forward", "pull")
TOLERANCE = 0.06


def _sim(session, robot, instance):
    return Client(session, robot, instance).sim


def _object(sim, oid: int) -> ObjectInfo:
    return next(o for o in sim.objects().objects if o.id == oid)


def _position(sim, oid: int):
    obj = _object(sim, oid)
    return obj.on_table, np.array(obj.pose.pos[:2])


def _place(session, robot, instance, entry: PlacementEntry) -> int:
    return place_alone(session, robot, instance, entry.name, entry.x, entry.y, entry.yaw)


def make_goal(session, robot, instance, entry: PlacementEntry, rng):
    """(behaviors run, goal position) or None when the moves left no usable goal."""
    sim = _sim(session, robot, instance)
    oid = _place(session, robot, instance, entry)
    _, start = _position(sim, oid)
    moves = [str(m) for m in rng.choice(MOVES, size=int(rng.integers(1, 4)))]
    for behavior in moves:
        sim.act(behavior=behavior, object=oid, timeout=120)
        sim.settle(max_time=2.0)
    on_table, end = _position(sim, oid)
    if not on_table or np.linalg.norm(end - start) <= TOLERANCE:
        return None
    return moves, start, end


def oracle(session, robot, instance, name, start, goal, depth=3) -> list[str] | None:
    """The moves an exhaustive search over the simulator finds to within TOLERANCE of
    ``goal`` from ``start`` (true poses; states within 1 cm of one already reached at that
    depth merged), or None."""
    sim = _sim(session, robot, instance)
    frontier = [((start[0], start[1], 0.0), [])]
    target = np.asarray(goal)
    for _ in range(depth):
        children = []
        for (x, y, yaw), path in frontier:
            for move in MOVES:
                oid = place_alone(session, robot, instance, name, x, y, yaw)
                effect = sim.act(behavior=move, object=oid, timeout=120).effect
                sim.settle(max_time=2.0)
                obj = _object(sim, oid)
                if effect in ("knocked", "disappeared") or not obj.on_table:
                    continue  # a dead end: the object cannot be put back as it lies
                pos = np.array(obj.pose.pos[:2])
                if np.all(np.abs(pos - target) <= TOLERANCE):  # the planner's test: per axis
                    return [*path, move]
                turned = float(Rotation.from_quat(obj.pose.orn).as_euler("xyz")[2])
                children.append((float(np.linalg.norm(pos - target)), pos, turned, [*path, move]))
        children.sort(key=lambda c: c[0])
        frontier, kept = [], []
        for _, pos, turned, path in children:  # one per place (1 cm)
            if all(np.linalg.norm(pos - k) > 0.01 for k in kept):
                kept.append(pos)
                frontier.append(((float(pos[0]), float(pos[1]), turned), path))
        if not frontier:
            return None
    return None


def uniform_goals(session, robot, instance, n: int, seed: int) -> UniformGoals:
    names = [o.name for o in _sim(session, robot, instance).catalogue().objects]
    trials = random_trials(names, n, seed)
    wins = collections.Counter()
    replies: dict[str, list[ExecuteReply]] = {d: [] for d in DISTANCES}
    for k, (name, start, goal) in enumerate(trials):
        found = oracle(session, robot, instance, name, start, goal)
        wins["oracle"] += found is not None
        line = [f"oracle: {'+'.join(found) if found else 'none'}"]
        for distance in DISTANCES:
            oid = place_alone(session, robot, instance, name, start[0], start[1])
            reply = execute(session, robot, oid, goal, distance, TOLERANCE)
            replies[distance].append(reply)
            wins[distance] += reply.success
            wins[f"{distance}_where_oracle"] += reply.success and found is not None
            line.append(f"{distance} {'reached' if reply.success else 'failed'}")
        print(
            f"uniform goal {k + 1:>2} {name:<20} {start} -> {goal}: {'; '.join(line)}", flush=True
        )
    reached = wins["oracle"]
    print(f"uniform_oracle {reached}/{n} ({100 * reached / n:.0f} %): every plan of <= 3 moves")
    runs = []
    for distance in DISTANCES:
        summary = plan_summary(
            f"uniform_{distance}", replies[distance], n, wins[f"{distance}_where_oracle"]
        )
        runs.append(summary)
        print(f"{summary_line(summary)}; of the oracle's {reached}: {summary.within_oracle}")
    return UniformGoals(n=n, oracle=reached, runs=runs)


def run_name(distance: str, max_replans: int, check: str) -> str:
    if not max_replans:
        return f"{distance}_open_loop"
    return distance if check == "position" else f"{distance}_check_{check}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--goals", type=int, default=50, help="reachable goals (0: none)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--uniform", type=int, default=0, help="uniform random goals too")
    parser.add_argument(
        "--json", help="write the figures here (data/plan_success.json: the report's)"
    )
    args = parser.parse_args()
    config = load_config(LauncherConfig, "launcher")
    report = PlanSuccess(
        measured=datetime.date.today().isoformat(),
        command=" ".join(["python benchmarks/bench_plan_success.py", *sys.argv[1:]]),
        tolerance=TOLERANCE,
    )
    session = open_session(config.router)
    try:
        instance = calibrated_worker(session, config)
        robot = config.robot
        placements = [
            p for p in _sim(session, robot, instance).placements(seed=0).placements if p.reachable
        ]
        rng = np.random.default_rng(args.seed)
        goals = []
        while len(goals) < args.goals:
            entry = placements[int(rng.integers(len(placements)))]
            made = make_goal(session, robot, instance, entry, rng)
            if made is not None:
                goals.append((entry, *made))
        runs = [(d, 3, "position") for d in DISTANCES] + [
            ("d_mm", 0, "position"),  # open loop: no re-plan
            ("d_mm", 3, "category"),  # the thesis's step check
            ("d_mm", 3, "label"),  # the oracle's: the tutor's label
        ]
        results = {run: [] for run in runs}
        for k, (entry, moves, _start, end) in enumerate(goals):
            for distance, max_replans, check in runs:
                oid = _place(session, robot, instance, entry)
                goal = (float(end[0]), float(end[1]))
                reply = execute(session, robot, oid, goal, distance, TOLERANCE, max_replans, check)
                results[(distance, max_replans, check)].append(reply)
                steps = " -> ".join(s.behavior for s in reply.steps) or "no step"
                verdict = "reached" if reply.success else f"failed: {reply.reason}"
                print(
                    f"goal {k + 1:>2} {entry.name:<20} made by {'+'.join(moves)}: "
                    f"{run_name(distance, max_replans, check)}: {steps}; {verdict}",
                    flush=True,
                )
        n = len(goals)
        summaries = []
        for distance, max_replans, check in runs if n else []:
            name = "reachable_" + run_name(distance, max_replans, check)
            summary = plan_summary(name, results[(distance, max_replans, check)], n)
            summaries.append(summary)
            print(summary_line(summary))
            print(f"{name}_failures {summary.failures}")
            if summary.agree:  # planned effect vs the tutor's label vs the observed category
                text = " ".join(f"{k} {100 * v:.0f} %" for k, v in summary.agree.items())
                print(f"{name}_labels {summary.executed} steps: {text}")
        report.reachable = summaries
        if args.uniform:
            report.uniform = uniform_goals(session, robot, instance, args.uniform, args.seed)
    finally:
        close_session(session, config.close_timeout)
    if args.json:
        inputs.write(Path(args.json), report)
        print(f"written to {args.json} (afford report shows it)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
