"""How an object moved during a behavior, from its pose series: motion features and the
adverb tutor (thesis 5.1: "slowly versus fast, uniformly versus with fluctuations").

The series is the simulator's (``Result.samples``, stored with every interaction): rows of
sim time, position and orientation (x, y, z, qx, qy, qz, qw) at 30 Hz from the start of
the behavior.

Features (``Motion``): the centre's displacement across the table and its path length,
the peak and mean speed while moving, how long it moved (first to last sample faster than
``REST_SPEED``), how far it turned about horizontal axes (rolling or tumbling; a spin about
the vertical is no turn over), and the bursts of its speed (runs above half the peak
separated by pauses of at least ``PAUSE``).

The adverb tutor labels a motion by three pairs, rules from the physics of a push and
fixed before any adverb accuracy was measured:

- ``near-far``: far when the centre ends at least ``FAR`` from where it was: three
  quarters of the thesis's 20 cm push (3.1.2). A push the table's edge shortened, a hand
  that slips off, or an object that stops against the fist's side end nearer;
- ``sliding-rolling``: rolling when its turn about horizontal axes times its rolling radius
  (half its true height) is at least half its path: a ball rolling without slipping turns
  by path / radius (ratio 1), a sliding box not at all (ratio 0); an object that tips over
  as it goes counts as rolling (it turned over);
- ``smoothly-jerkily``: jerkily when its speed fell below half its peak for at least
  ``PAUSE`` and rose above it again (two bursts or more: stick-slip, a hand that loses and
  regains the object, a topple), smoothly otherwise.

Only motions the effect tutor called a move (moved-left/right/forward, pulled) are
labelled: an object that did not move has no manner of moving, one that fell over or left
the table has its own effect.

Not labelled: fast-slow. Every push and pull moves the hand at 0.15 m/s, and the objects it
moves peak at 0.135-0.26 m/s (run of 2026-12-16); "fast" only ever meant "knocked", which
is an effect already. It needs behaviors with a speed.
"""

from __future__ import annotations

import dataclasses

import numpy as np

FAR = 0.15  # m: three quarters of the thesis's 20 cm push
PAUSE = 0.1  # s below half the peak speed that splits a motion into two bursts
REST_SPEED = 0.01  # m/s: slower than this the object is at rest (sim ground truth: no noise)
ROLLING = 0.5  # turn x radius / path at or above which the object rolled
MOVES = ("moved-left", "moved-right", "moved-forward", "pulled")
MOVING = ("push-left", "push-right", "push-forward", "pull")  # the behaviors that move things
PAIRS = ("near-far", "sliding-rolling", "smoothly-jerkily")
WORDS = {p: tuple(p.split("-")) for p in PAIRS}


@dataclasses.dataclass(frozen=True)
class Motion:
    displacement: float  # m, start to end across the table
    path: float  # m, along the way
    peak_speed: float  # m/s
    mean_speed: float  # m/s while moving
    duration: float  # s from first to last moving sample
    turn: float  # rad about horizontal axes, summed over the series
    bursts: int  # runs of speed above half the peak, split by pauses >= PAUSE


def _bursts(fast: np.ndarray, gap: int) -> int:
    """Runs of True in ``fast`` split by at least ``gap`` False samples."""
    runs, quiet, inside = 0, gap, False
    for f in fast:
        if f:
            if not inside and quiet >= gap:
                runs += 1
            inside, quiet = True, 0
        else:
            inside = False
            quiet += 1
    return runs


def motion(samples) -> Motion:
    """The motion features of one pose series (rows t, x, y, z, qx, qy, qz, qw)."""
    from scipy.spatial.transform import Rotation  # here: the bus schema imports this module

    s = np.asarray(samples, dtype=float).reshape(-1, 8)
    if len(s) < 2:
        return Motion(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0)
    t, xy, q = s[:, 0], s[:, 1:3], s[:, 4:8]
    steps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    dt = np.diff(t)
    dt[dt <= 0] = np.nan
    speed = np.nan_to_num(steps / dt)
    moving = speed > REST_SPEED
    peak = float(speed.max())
    if moving.any():
        idx = np.flatnonzero(moving)
        duration = float(t[idx[-1] + 1] - t[idx[0]])
        mean = float(speed[moving].mean())
    else:
        duration, mean = 0.0, 0.0
    rotations = Rotation.from_quat(q)
    turns = (rotations[1:] * rotations[:-1].inv()).as_rotvec()  # world-frame increments
    turn = float(np.linalg.norm(turns[:, :2], axis=1).sum())
    period = float(np.nanmedian(dt)) if np.isfinite(dt).any() else 1 / 30
    gap = max(1, int(round(PAUSE / period)))
    bursts = _bursts(speed >= peak / 2, gap) if peak > REST_SPEED else 0
    return Motion(
        displacement=float(np.linalg.norm(xy[-1] - xy[0])),
        path=float(steps.sum()),
        peak_speed=peak,
        mean_speed=mean,
        duration=duration,
        turn=turn,
        bursts=bursts,
    )


def adverbs(m: Motion, radius: float) -> dict[str, str]:
    """The tutor's adverb of each pair for a move (see the module docstring); ``radius``:
    the object's rolling radius (half its true height), m."""
    if radius <= 0:
        raise ValueError(f"radius must be > 0 m, got {radius}")
    rolled = m.path > 0 and m.turn * radius >= ROLLING * m.path
    return {
        "near-far": "far" if m.displacement >= FAR else "near",
        "sliding-rolling": "rolling" if rolled else "sliding",
        "smoothly-jerkily": "jerkily" if m.bursts >= 2 else "smoothly",
    }
