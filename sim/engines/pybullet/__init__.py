"""The pybullet engine (``sim.engine.Engine``): the project's first, and its default."""

from __future__ import annotations

from sim.engines.pybullet.engine import PybulletEngine, PybulletKinematics


def make(gui: bool = False) -> PybulletEngine:
    return PybulletEngine(gui=gui)


def kinematics() -> PybulletKinematics:
    return PybulletKinematics()
