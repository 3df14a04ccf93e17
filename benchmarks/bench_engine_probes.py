"""The physical probes the MuJoCo engine's settings were chosen on, run on each engine.

    python benchmarks/bench_engine_probes.py [--engine pybullet|mujoco|both]

None of them is a thesis task or reads a tutor's label: they are the physics a behavior
rests on (docs/engines.md, "Settings and why"). Prints ``name value unit`` lines per engine:

- servo: an arm's joints commanded 0.5 rad away, the largest error 1/24 s and 1/8 s later
  and after 0.5 s (the motors' lag and their sag under gravity), and the error while
  following a 1 s ramp of angles (the lag a behavior's path sees);
- slide: a box-cube sent along the table at 1 m/s, the friction coefficient its stopping
  distance gives; roll: a tennis ball sent rolling at 0.5 m/s, how far it goes in 4 s;
- rest: every catalogue object set down, how far its centre creeps in the next 2 s;
- hold: a can top-grasped and lifted, how far it slips in the hand in the next 2 s;
- push: box-cube pushed left by the fist at 0.15 m/s, the steps in contact and the box's
  fastest speed (a fist that kicks sends it ahead at several times the hand's speed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.arm import Arm  # noqa: E402
from sim.behaviors import act  # noqa: E402
from sim.engine import ENGINES  # noqa: E402
from sim.objects import load_catalogue  # noqa: E402
from sim.world import DT, World  # noqa: E402

CATALOGUE = load_catalogue()


def servo(world: World) -> dict[str, float]:
    arm = Arm(world, "r")
    q0 = arm.q_cmd.copy()
    q1 = q0.copy()
    q1[2] -= 0.5
    q1[5] -= 0.3
    arm.command(q1)
    errors = []
    for _ in range(120):
        arm.tick()
        errors.append(float(np.abs(arm.measured() - q1).max()))
    arm.posture(q0)
    start, ramp = arm.q_cmd.copy(), []
    for k in range(240):
        if k % 4 == 0:
            arm.command(start + (k / 240) * (q1 - start))
        arm.tick()
        if k >= 48:
            ramp.append(float(np.abs(arm.measured() - arm.q_cmd).max()))
    return {
        "servo_error_after_1/24s": errors[9],
        "servo_error_after_1/8s": errors[29],
        "servo_error_after_0.5s": errors[-1],
        "servo_ramp_lag": float(np.mean(ramp)),
    }


def kick(world: World, oid: int, linear, angular) -> None:
    """Set an object moving (the probes' only reach past the seam)."""
    engine, handle = world.engine, world.get(oid).handle
    if engine.name == "pybullet":
        import pybullet as pb

        pb.resetBaseVelocity(handle, linear, angular, physicsClientId=engine.client)
    else:
        _, v = engine._qadr(handle)
        engine.data.qvel[v : v + 3] = linear
        rot = engine.data.xmat[engine.body_of[handle]].reshape(3, 3)
        engine.data.qvel[v + 3 : v + 6] = rot.T @ np.asarray(angular, dtype=float)


def slide_and_roll(world: World) -> dict[str, float]:
    world.reset(0)
    box = world.spawn(CATALOGUE["box-cube"], -0.35, -0.1)
    world.settle(1.0)
    y0 = world.pose(box)[0][1]
    kick(world, box, (0.0, 1.0, 0.0), (0.0, 0.0, 0.0))
    world.step(480)
    slid = world.pose(box)[0][1] - y0
    world.reset(0)
    ball = world.spawn(CATALOGUE["ball-tennis"], -0.35, -0.1)
    world.settle(1.0)
    y0 = world.pose(ball)[0][1]
    radius = CATALOGUE["ball-tennis"].radius
    kick(world, ball, (0.0, 0.5, 0.0), (-0.5 / radius, 0.0, 0.0))  # rolling, not sliding
    world.step(960)
    return {"slide_friction": 1.0 / (2 * 9.81 * slid), "roll_4s_m": world.pose(ball)[0][1] - y0}


def rest(world: World) -> dict[str, float]:
    worst = 0.0
    for spec in CATALOGUE.values():
        world.reset(0)
        oid = world.spawn(spec, -0.30, 0.0, 0.3)
        world.settle(2.0)
        p0 = world.pose(oid)[0]
        world.step(480)
        worst = max(worst, float(np.linalg.norm(world.pose(oid)[0] - p0)))
    return {"rest_creep_2s_max_m": worst}


def hold(world: World) -> dict[str, float]:
    world.reset(0)
    oid = world.spawn(CATALOGUE["cylinder-can"], -0.30, 0.05, 0.3)
    world.settle(1.0)
    act(world, oid, "top-grasp")
    hand = world.engine.link_pose("r_hand_tool")[0]
    rel0 = world.pose(oid)[0] - hand
    world.step(480)
    rel1 = world.pose(oid)[0] - world.engine.link_pose("r_hand_tool")[0]
    return {"hold_slip_2s_m": float(np.linalg.norm(rel1 - rel0)), "held": float(world.held == oid)}


def push(world: World) -> dict[str, float]:
    world.reset(0)
    oid = world.spawn(CATALOGUE["box-cube"], -0.28, 0.10)
    world.settle(1.0)
    step, speeds, contact = world.step, [], [0]
    positions = []

    def watched(n: int = 1) -> None:
        for _ in range(n):
            step()
            positions.append(world.pose(oid)[0][:2].copy())
            contact[0] += world.robot_touches(oid)

    world.step = watched
    act(world, oid, "push-left")
    world.step = step
    p = np.array(positions)
    speeds = np.linalg.norm(np.diff(p, axis=0), axis=1) / DT
    return {"push_contact_steps": float(contact[0]), "push_box_peak_speed": float(speeds.max())}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--engine", choices=(*ENGINES, "both"), default="both")
    args = parser.parse_args()
    for engine in ENGINES if args.engine == "both" else (args.engine,):
        world = World(seed=0, engine=engine)
        figures = {}
        for probe in (servo, slide_and_roll, rest, hold, push):
            world.reset(0)
            figures.update(probe(world))
        world.close()
        for name, value in figures.items():
            print(f"{engine}_{name} {value:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
