"""Objects perceived as their own, by kind of scene (issue 43, item 0).

    python benchmarks/bench_scenes.py [--scenes 20] [--seed 0] [--kinds apart touching ...]

Each scene is drawn from ``--seed`` and rendered once by the Kinect model (its noise
seeded too); the pipeline's ``detect`` runs on the frame with the true camera pose as the
transform (as ``bench_perception_accuracy.py`` does: calibration's error is measured
apart). Kinds:

- ``apart``: 3-5 catalogue objects at random spots and yaws, their axis-aligned footprints
  2 cm or more apart;
- ``touching``: 3-5 objects in a row across the table (yaw 0), half the gaps between
  neighbours 0-0.5 cm, the others 2-5 cm;
- ``stacked``: a small object resting on a box, and a third object apart;
- ``fallen``: a box or cylinder lying on its side, beside one or two upright objects.

An object is in view when 100 or more pixels of the frame show it (rendered with and
without it). It is perceived as its own when one detection is matched to it alone (one
to one, centres within 6 cm in the table's plane, the nearest in 3-D) and that
detection's footprint is no more than 3 cm larger than the object's own: a detection
that took in a neighbour is not the object's own.
Prints, per kind, objects in view and perceived as their own, and each miss.

``--data DIR``: instead, a run's hand pushes in DIR's store whose object perception
lost: seen before the behavior, not after (presence 0), while the simulator still had it
on the table (its true height above the floor), counted by the tutor's label.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_perception_accuracy import POSE, VISIBLE, render, visible_pixels  # noqa: E402
from scipy.optimize import linear_sum_assignment  # noqa: E402

from services.kinect.mirror import Mirror  # noqa: E402
from services.kinect.model import KinectModel  # noqa: E402
from services.perception.pipeline import PipelineSettings, detect  # noqa: E402
from sim.objects import load_catalogue  # noqa: E402
from sim.world import TABLE_TOP, World, quat_from_euler  # noqa: E402

KINDS = ("apart", "touching", "stacked", "fallen")
WITHIN = 0.06  # a detection's centre this near the object's (m)
LARGER = 0.03  # a detection's footprint no more than this larger than the object's (m)


def footprint(world: World, oid: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = world.aabb(oid)
    return np.asarray(lo), np.asarray(hi)


def gap(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    """The gap (m) between two axis-aligned footprints (negative: they overlap)."""
    (alo, ahi), (blo, bhi) = a, b
    dx = max(blo[0] - ahi[0], alo[0] - bhi[0])
    dy = max(blo[1] - ahi[1], alo[1] - bhi[1])
    return max(dx, dy)


def apart(world, catalogue, names, rng) -> list[int]:
    n, ids = int(rng.integers(3, 6)), []
    while len(ids) < n:
        oid = world.spawn(catalogue[names[int(rng.integers(len(names)))]], 0.0, 0.6)
        for _ in range(200):
            x, y = rng.uniform(-0.46, -0.2), rng.uniform(-0.3, 0.3)
            world.place(oid, x, y, float(rng.uniform(-1, 1)))
            if all(gap(footprint(world, oid), footprint(world, o)) >= 0.02 for o in ids):
                ids.append(oid)
                break
        else:
            world.remove(oid)
    return ids


def touching(world, catalogue, names, rng) -> list[int]:
    n = int(rng.integers(3, 6))
    gaps = rng.permutation([*rng.uniform(0, 0.005, n // 2), *rng.uniform(0.02, 0.05, n - 1)])
    x, ids, y = float(rng.uniform(-0.40, -0.28)), [], -0.3
    for i in range(n):
        oid = world.spawn(catalogue[names[int(rng.integers(len(names)))]], 0.0, 0.6)
        lo, hi = footprint(world, oid)
        y_at = y + (0.0 if i == 0 else float(gaps[i - 1])) + (hi[1] - lo[1]) / 2
        world.place(oid, x, y_at, 0.0)
        lo, hi = footprint(world, oid)
        y += (0.0 if i == 0 else float(gaps[i - 1])) + (hi[1] - lo[1])
        ids.append(oid)
    return ids


def stacked(world, catalogue, names, rng) -> list[int]:
    wide = [n for n in names if min(catalogue[n].extents[:2]) > 0.1]
    boxes = [n for n in wide if catalogue[n].shape == "box"]
    small = [n for n in names if 0 < max(catalogue[n].extents[:2]) < 0.08]
    base = world.spawn(catalogue[boxes[int(rng.integers(len(boxes)))]], -0.32, -0.05, 0.0)
    _, hi = footprint(world, base)
    spec = catalogue[small[int(rng.integers(len(small)))]]
    top = world.spawn(spec, -0.32, -0.05, 0.0, z=float(hi[2]) + spec.extents[2] / 2 + 0.002)
    other = world.spawn(catalogue[names[int(rng.integers(len(names)))]], -0.34, 0.2, 0.0)
    return [base, top, other]


def fallen(world, catalogue, names, rng) -> list[int]:
    lying = [n for n in names if catalogue[n].shape in ("box", "cylinder")]
    spec = catalogue[lying[int(rng.integers(len(lying)))]]
    oid = world.spawn(spec, -0.34, -0.1, 0.0)
    radius = min(spec.extents[:2]) / 2 if spec.shape == "cylinder" else spec.extents[0] / 2
    orn = quat_from_euler((math.pi / 2, 0.0, float(rng.uniform(-1, 1))))
    world.set_pose(oid, (-0.34, -0.1, TABLE_TOP + radius + 0.002), orn)
    ids = [oid]
    for y in (0.12, 0.28)[: int(rng.integers(1, 3))]:
        ids.append(world.spawn(catalogue[names[int(rng.integers(len(names)))]], -0.34, y, 0.0))
    return ids


def own(world, ids: list[int], found) -> list[bool]:
    """Per object: whether one detection is its own (matched to it, not much larger)."""
    centres = [(lo + hi) / 2 for lo, hi in (footprint(world, o) for o in ids)]
    matched: list = [None] * len(ids)
    if ids and found:  # one to one (Hungarian) by 3-D distance: a stack's two share a footprint
        cost = np.array([[np.linalg.norm(d.box[:3] - c) for d in found] for c in centres])
        flat = np.array([[np.linalg.norm(d.box[:2] - c[:2]) for d in found] for c in centres])
        cost[flat > WITHIN] = 1e6
        for r, k in zip(*linear_sum_assignment(cost), strict=True):
            matched[r] = found[k] if cost[r, k] < 1e6 else None
    out = []
    for oid, det in zip(ids, matched, strict=True):
        lo, hi = footprint(world, oid)
        size = max(hi[0] - lo[0], hi[1] - lo[1])
        out.append(det is not None and max(det.box[4], det.box[5]) <= size + LARGER)
    return out


def lost_pushes(data: Path) -> None:
    from collections import Counter

    from services.affordance.store import ExperienceStore, default_path

    store = ExperienceStore(default_path(data))
    for run in store.runs():
        lost, total = Counter(), 0
        for item in store.interactions(run, samples=False):
            if item.truth.unseen or not item.behavior.startswith("push-") or item.truth.tool:
                continue
            total += 1
            if item.after[-1] == 0 and item.truth.after.pos[2] > TABLE_TOP - 0.05:
                lost[item.label] += 1
        if total:
            share = 100 * sum(lost.values()) / total
            print(f"{run}_pushes_lost {sum(lost.values())}/{total}  ({share:.1f} %)  "
                  f"{dict(lost.most_common())}")  # fmt: skip
    store.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenes", type=int, default=20, help="scenes of each kind")
    parser.add_argument("--seed", type=int, default=0, help="the scenes' and the noise's seed")
    parser.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS))
    parser.add_argument("--data", type=Path, help="a run's data folder: its pushes' lost objects")
    args = parser.parse_args()
    if args.data:
        lost_pushes(args.data)
        return 0
    catalogue = load_catalogue()
    names = sorted(catalogue)
    model = KinectModel()
    mirror = Mirror(model)
    world = World(seed=0)
    for kind in args.kinds:
        rng = np.random.default_rng([args.seed, KINDS.index(kind)])
        in_view = seen = 0
        for scene in range(args.scenes):
            world.reset(0)
            ids = globals()[kind](world, catalogue, names, rng)
            world.settle(1.0)
            noisy, _ = render(world, mirror, model, rng)
            found, _ = detect(noisy, model, POSE, PipelineSettings())
            shown = [visible_pixels(world, mirror, o, noisy) >= VISIBLE for o in ids]
            mine = own(world, [o for o, s in zip(ids, shown, strict=True) if s], found)
            in_view += len(mine)
            seen += sum(mine)
            if not all(mine):
                placed = [world.get(o).spec.name for o, s in zip(ids, shown, strict=True) if s]
                lost = [n for n, m in zip(placed, mine, strict=True) if not m]
                print(f"# {kind} scene {scene}: {len(found)} detections of {len(mine)}; "
                      f"not its own: {', '.join(lost)}")  # fmt: skip
        share = 100 * seen / max(1, in_view)
        print(f"{kind}_perceived_as_own {seen}/{in_view}  ({share:.1f} %)")
    mirror.close()
    world.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
