"""Placements of the catalogue objects on the table: the thesis's 413 noun instances.

Each object is placed several times at a seeded random position and yaw: most inside the
robot's workspace, about one in ten beyond its reach (far end of the table), so that the
no-change effect of an unreachable object is in the data as it was in the thesis.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sim.objects import ObjectSpec

TOTAL = 413  # noun instances in the thesis (3.4.3)
REACH_X = (-0.38, -0.22)  # m, robot frame: inside the workspace, in front of the body,
REACH_Y = (-0.12, 0.12)  # where a 20 cm push leaves the object on the table
FAR_X = (-0.62, -0.54)  # beyond the arm's reach, still on the table
FAR_SHARE = 0.1


@dataclasses.dataclass(frozen=True)
class Placement:
    """One noun instance: object name, its placement index, pose on the table (m, rad)."""

    name: str
    index: int
    x: float
    y: float
    yaw: float

    @property
    def reachable(self) -> bool:
        return self.x >= REACH_X[0]


def placements(
    catalogue: dict[str, ObjectSpec], seed: int = 0, total: int = TOTAL
) -> list[Placement]:
    """``total`` placements spread as evenly as possible over the objects, seeded."""
    rng = np.random.default_rng(seed)
    names = sorted(catalogue)
    base, extra = divmod(total, len(names))
    out = []
    for k, name in enumerate(names):
        for i in range(base + (k < extra)):
            far = rng.random() < FAR_SHARE
            x = rng.uniform(*(FAR_X if far else REACH_X))
            y = rng.uniform(*REACH_Y)
            yaw = rng.uniform(-np.pi / 2, np.pi / 2)
            out.append(
                Placement(name, i, round(float(x), 4), round(float(y), 4), round(float(yaw), 4))
            )
    return out
