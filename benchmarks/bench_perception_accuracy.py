"""Perception accuracy against simulator ground truth over the catalogue.

    python benchmarks/bench_perception_accuracy.py [--placements 3] [--scenes 40]

1. Every catalogue object alone at its first ``--placements`` reachable experiment
   placements: position error (xy of the box centre vs the object's true centre: a mug's
   box includes its handle, so mugs come out up to ~1 cm toward the handle), dimension
   error against the visible extents (the same pipeline on the noise-free render: what the
   camera can see at all), yaw error for boxes (mod 90 degrees: a box's PCA axes are only
   defined up to its symmetry).
2. ``--scenes`` random scenes of 1-5 objects, footprints at least 3 cm apart: whether all
   objects were found, and whether all those in view were (100 pixels or more of the
   Kinect's frame show them: an object behind another, or in its projector shadow, can be
   hidden whole).
Uses the true camera pose as the transform (the calibration error, measured separately, is
0.1-0.2 degrees and 3-4 mm). Prints p50/p90/max of each error.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import msgspec  # noqa: E402
import numpy as np  # noqa: E402
import pybullet as pb  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from services.kinect.mirror import Mirror  # noqa: E402
from services.kinect.model import KinectModel, look_at  # noqa: E402
from services.perception.pipeline import PipelineSettings, detect  # noqa: E402
from services.simulator.scene import scene_message  # noqa: E402
from sim.objects import load_catalogue  # noqa: E402
from sim.placements import placements  # noqa: E402
from sim.world import World  # noqa: E402

VISIBLE = 100  # pixels of an object in view (with 2x2 subsampling and 8 mm voxels, ~25 points)
POSE = look_at((-1.0, 0.0, 0.45), (-0.3, 0.0, -0.05))


def render(world: World, mirror: Mirror, model: KinectModel, rng) -> tuple[np.ndarray, np.ndarray]:
    mirror.rebuild(scene_message(world, "bench"))
    _, depth = mirror.render(POSE)
    ideal = np.where(np.isfinite(depth), np.round(depth * 1000), 0).astype(np.uint16)
    return model.apply(depth, rng), ideal


def visible_pixels(world: World, mirror: Mirror, body: int, frame: np.ndarray) -> int:
    """How many pixels show ``body`` in the Kinect's ``frame``: the body's pixels of the
    noise-free render (rendered with and without it) that the frame holds a depth for (the
    projector's shadow blanks some)."""
    scene = scene_message(world, "bench")
    mirror.rebuild(scene)
    _, full = mirror.render(POSE)
    mirror.rebuild(msgspec.structs.replace(scene, bodies=[b for b in scene.bodies if b.id != body]))
    _, without = mirror.render(POSE)
    with np.errstate(invalid="ignore"):
        changed = np.isfinite(full) & ~(np.abs(full - without) < 1e-4)
    return int(np.sum(changed & (frame > 0)))


def summary(name: str, values: list[float], unit: str, scale: float = 1.0) -> None:
    v = np.abs(np.asarray(values)) * scale
    if v.size == 0:
        print(f"{name} (n=0)")
        return
    print(f"{name}_p50 {np.percentile(v, 50):.2f} {unit}")
    print(f"{name}_p90 {np.percentile(v, 90):.2f} {unit}")
    print(f"{name}_max {v.max():.2f} {unit}  (n={len(v)})")


def single_objects(world, mirror, model, rng, catalogue, intrinsics, per_object: int) -> None:
    """Each object alone at its first placements: the box's position, size and yaw errors
    against the truth (and a noise-free view), and the misses."""
    pos_err, dim_err, yaw_err, missed = [], [], [], []
    worst: list[tuple[float, str, str]] = []
    shape_err: dict[str, list[float]] = {}
    dim_noun: dict[str, list[float]] = {}
    by_name: dict[str, list] = {}
    for p in placements(catalogue, seed=0):
        if not p.reachable or len(by_name.get(p.name, [])) >= per_object:
            continue
        world.reset(0)
        oid = world.spawn(catalogue[p.name], p.x, p.y, p.yaw)
        world.settle(1.0)
        noisy, ideal = render(world, mirror, model, rng)
        found, _ = detect(noisy, intrinsics, POSE, PipelineSettings())
        visible, _ = detect(ideal, intrinsics, POSE, PipelineSettings())
        by_name.setdefault(p.name, []).append(1)
        if len(found) != 1 or len(visible) != 1:
            missed.append(f"{p.name}#{p.index}: found {len(found)}")
            continue
        pos, orn = world.pose(oid)
        box, truth = found[0].box, visible[0].box
        pos_err.append(float(np.hypot(*(box[:2] - pos[:2]))))
        worst.append((pos_err[-1], "position", f"{p.name}#{p.index}"))
        shape_err.setdefault(catalogue[p.name].noun, []).append(pos_err[-1])
        # (theta, dim_x, dim_y) and (theta + 90 deg, dim_y, dim_x) are the same box
        diff = np.r_[np.sort(box[4:6]) - np.sort(truth[4:6]), box[6] - truth[6]]
        dim_err += list(diff)
        worst.append(
            (float(np.abs(diff).max()), "dimension", f"{p.name}#{p.index} {box[4:]} vs {truth[4:]}")
        )
        dim_noun.setdefault(catalogue[p.name].noun, []).extend(diff)
        if catalogue[p.name].shape == "box":
            yaw = pb.getEulerFromQuaternion(orn)[2]
            d = (box[3] - yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4
            yaw_err.append(float(np.degrees(d)))
    summary("position_error", pos_err, "cm", 100)
    for noun, errors in sorted(shape_err.items()):
        summary(f"position_error_{noun}", errors, "cm", 100)
    summary("dimension_error", dim_err, "cm", 100)
    for noun, errors in sorted(dim_noun.items()):
        summary(f"dimension_error_{noun}", errors, "cm", 100)
    summary("box_yaw_error", yaw_err, "deg")
    for error, kind, where in sorted(worst, reverse=True)[:6]:
        print(f"# worst: {kind} {100 * error:.2f} cm at {where}")
    print(f"single_object_misses {len(missed)}  {missed[:5]}")


def scenes(world, mirror, model, rng, catalogue, intrinsics, args) -> None:
    """Scenes of 1-5 objects at random spots: how often every object (and every object in
    view) is found."""
    names = sorted(catalogue)
    counts = {k: [0, 0, 0] for k in range(1, 6)}
    for scene in range(args.scenes):
        n = int(rng.integers(1, 6))
        world.reset(0)
        placed, discs, ids = [], [], []
        while len(placed) < n:  # random spots whose footprints keep a 3 cm gap
            name = names[int(rng.integers(len(names)))]
            x, y = rng.uniform(-0.46, -0.2), rng.uniform(-0.25, 0.25)
            radius = float(np.hypot(*catalogue[name].extents[:2])) / 2
            if all(np.hypot(x - dx, y - dy) > radius + dr + 0.03 for dx, dy, dr in discs):
                ids.append(world.spawn(catalogue[name], x, y, float(rng.uniform(-1, 1))))
                placed.append(name)
                discs.append((x, y, radius))
        world.settle(1.0)
        noisy, _ = render(world, mirror, model, rng)
        found, _ = detect(noisy, intrinsics, POSE, PipelineSettings())
        shown = [visible_pixels(world, mirror, body, noisy) for body in ids]
        visible = sum(pixels >= VISIBLE for pixels in shown)
        counts[n][0] += 1
        counts[n][1] += int(len(found) == n)
        counts[n][2] += int(len(found) == visible)
        if len(found) != visible:
            where = [np.round(world.pose(body)[0], 2).tolist() for body in ids]
            print(f"# scene of {n}, {visible} in view: found {len(found)}; placed, at, pixels:")
            for name, at, pixels in zip(placed, where, shown, strict=True):
                print(f"#   {name} {at} {pixels}")
            if args.save_misses:
                args.save_misses.mkdir(parents=True, exist_ok=True)
                path = args.save_misses / f"scene{scene}.npz"
                np.savez(path, depth=noisy, pose=POSE, placed=placed, at=where, pixels=shown)
                print(f"#   frame saved to {path}")
    for n, (scenes, right, right_visible) in counts.items():
        print(f"scenes_{n}_objects_all_found {right}/{scenes}")
        print(f"scenes_{n}_objects_all_in_view_found {right_visible}/{scenes}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--placements", type=int, default=3)
    parser.add_argument("--scenes", type=int, default=40)
    parser.add_argument("--save-misses", type=Path, help="folder for the frames of missed scenes")
    args = parser.parse_args()
    catalogue = load_catalogue()
    model = KinectModel()
    mirror = Mirror(model)
    intrinsics = model  # the model is its own pinhole
    rng = np.random.default_rng(0)
    world = World(seed=0)
    single_objects(world, mirror, model, rng, catalogue, intrinsics, args.placements)
    scenes(world, mirror, model, rng, catalogue, intrinsics, args)
    mirror.close()
    world.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
