"""``afford demo``: the thesis's Fig. 4.3 scenario, and plan success over random goals.

Fig. 4.3: a box in front of the robot is to end up to its right and farther away; the
thesis's robot planned push-right then push-forward with d_mm, and found no plan with d_pm
or d_e. Here the same goal is planned and executed with each distance.

``--goals N``: N seeded random trials per distance. Each spawns a random catalogue object
at a random reachable spot, draws a goal position 10-25 cm away on the table, executes the
plan with re-planning, and counts a success when the perceived final position is within
the goal's tolerance. Prints one line per trial and the success rate per distance.
"""

from __future__ import annotations

import collections

import numpy as np
import zenoh

from afford.experiment.novel import calibrated_worker
from afford.report.inputs import PlanRun
from bus_schema.errors import RpcError
from bus_schema.planner import ExecuteReply, PositionGoal
from core.distances import DISTANCES
from services.common.client import Client

FIG_4_3 = {"object": "box-cube", "start": (-0.26, -0.08), "goal": (-0.46, 0.12)}


def place_alone(session, robot, instance, name, x, y, yaw=0.0) -> int:
    """A fresh table (arms parked, perception's tracks cleared) with one catalogue object
    at (x, y, yaw), settled; returns its id."""
    bus = Client(session, robot, instance)
    bus.sim.reset(seed=0)
    bus.perception.reset_tracks()
    spawned = bus.sim.spawn(name=name, x=x, y=y, yaw=yaw)
    bus.sim.settle(max_time=2.0)
    return spawned.object.id


def execute(
    session, robot, oid, goal, distance, tolerance=0.06, max_replans=3, check="position"
) -> ExecuteReply:
    """The planner's execute to the position ``goal``; a refusal reads as a failed reply.
    ``check``: what judges a step (bus_schema.planner.Execute)."""
    planner = Client(session, robot).planner
    target = PositionGoal(x=goal[0], y=goal[1], tolerance=tolerance)
    try:
        reply = planner.execute(
            object=oid,
            distance=distance,
            max_replans=max_replans,
            goal=target,
            check=check,
            timeout=900,
        )
        return reply
    except RpcError as exc:
        return refused(exc)


def refused(exc: RpcError) -> ExecuteReply:
    """A planner's refusal (no plan, a bad goal) as the failed reply it amounts to."""
    return ExecuteReply(success=False, steps=[], replans=0, final=[], reason=str(exc))


def _trial(session, robot, instance, name, start, goal, distance) -> ExecuteReply:
    oid = place_alone(session, robot, instance, name, start[0], start[1])
    return execute(session, robot, oid, goal, distance)


def line_of(reply: ExecuteReply) -> str:
    steps = " -> ".join(f"{s.behavior} ({s.planned}/{s.observed})" for s in reply.steps)
    verdict = "reached" if reply.success else f"failed: {reply.reason}"
    return f"{steps or 'no step'}; re-plans {reply.replans}; {verdict}"


def plan_summary(
    name: str, replies: list[ExecuteReply], n: int, within: int | None = None
) -> PlanRun:
    """One run of a plan benchmark (replies of execute): successes of ``n`` with the 95 %
    Wilson interval, steps and re-plans per success, failure reasons, and over the executed
    steps how often the planned effect, the tutor's label and the observed category agree.
    ``within``: of an oracle's successes, how many this run had too."""
    from scipy.stats import binomtest

    wins = [r for r in replies if r.success]
    ci = binomtest(len(wins), n).proportion_ci(0.95, method="wilson")
    reasons = collections.Counter(
        r.reason.split(":")[0].split(" (")[0] for r in replies if not r.success
    )
    executed = [s for r in replies for s in r.steps]
    agree = {}
    if executed:
        agree = {
            "planned=tutor": float(np.mean([s.planned == s.label for s in executed])),
            "observed=tutor": float(np.mean([s.observed == s.label for s in executed])),
            "planned=observed": float(np.mean([s.planned == s.observed for s in executed])),
        }
    return PlanRun(
        name=name,
        wins=len(wins),
        n=n,
        low=float(ci.low),
        high=float(ci.high),
        steps=float(np.mean([len(r.steps) for r in wins])) if wins else None,
        replans=float(np.mean([r.replans for r in wins])) if wins else None,
        failures=dict(reasons),
        executed=len(executed),
        agree=agree,
        within_oracle=within,
    )


def summary_line(s: PlanRun) -> str:
    steps = "-" if s.steps is None else f"{s.steps:.2f}"
    replans = "-" if s.replans is None else f"{s.replans:.2f}"
    return (
        f"{s.name} {s.wins}/{s.n} ({100 * s.wins / s.n:.0f} %, 95 % Wilson "
        f"{100 * s.low:.0f}-{100 * s.high:.0f} %) steps/success {steps} "
        f"re-plans/success {replans}"
    )


def random_trials(names: list[str], n: int, seed: int) -> list[tuple[str, tuple, tuple]]:
    """``n`` seeded (object, start, goal): the start in front of the robot, the goal 10-25 cm
    away in a uniform direction, on the table (not reachable by construction)."""
    rng = np.random.default_rng(seed)
    trials = []
    for _ in range(n):
        name = str(rng.choice(names))
        start = (float(rng.uniform(-0.36, -0.24)), float(rng.uniform(-0.10, 0.10)))
        while True:
            angle, reach = rng.uniform(0, 2 * np.pi), rng.uniform(0.10, 0.25)
            goal = (start[0] + reach * np.cos(angle), start[1] + reach * np.sin(angle))
            if -0.55 <= goal[0] <= -0.12 and -0.30 <= goal[1] <= 0.30:
                break
        trials.append((name, start, (round(float(goal[0]), 3), round(float(goal[1]), 3))))
    return trials


def cmd_demo(session: zenoh.Session, config, goals: int, seed: int) -> int:
    robot, instance = config.robot, calibrated_worker(session, config)
    print(
        f"Fig. 4.3: {FIG_4_3['object']} from {FIG_4_3['start']} to {FIG_4_3['goal']} "
        "(thesis: push-right then push-forward with d_mm; d_pm and d_e fail)"
    )
    for distance in DISTANCES:
        reply = _trial(
            session, robot, instance, FIG_4_3["object"], FIG_4_3["start"], FIG_4_3["goal"], distance
        )
        print(f"  {distance}: {line_of(reply)}")
    if goals <= 0:
        return 0
    names = [o.name for o in Client(session, robot, instance).sim.catalogue().objects]
    trials = random_trials(names, goals, seed)
    wins = {d: 0 for d in DISTANCES}
    for k, (name, start, goal) in enumerate(trials):
        for distance in DISTANCES:
            reply = _trial(session, robot, instance, name, start, goal, distance)
            wins[distance] += reply.success
            print(f"trial {k + 1:>2} {name:<20} {distance}: {line_of(reply)}", flush=True)
    for distance in DISTANCES:
        print(
            f"plan_success_{distance} {wins[distance]}/{goals} "
            f"({100 * wins[distance] / goals:.0f} %)"
        )
    return 0
