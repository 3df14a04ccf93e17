"""The MuJoCo engine (``sim.engine.Engine``): the same robot, table and objects built with
``MjSpec``; no rendering (the Kinect renders the scene messages itself)."""

from __future__ import annotations

from sim.engines.mujoco.engine import MujocoEngine, MujocoKinematics


def make(gui: bool = False) -> MujocoEngine:
    return MujocoEngine(gui=gui)


def kinematics() -> MujocoKinematics:
    return MujocoKinematics()
