"""Touching, stacked and fallen objects, each seen as its own (services/perception/segment.py,
the tracker's match of an object on its side): rendered by the Kinect model, seeded."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from services.kinect.mirror import Mirror
from services.kinect.model import KinectModel, look_at
from services.perception.pipeline import PipelineSettings, detect
from services.perception.segment import _join_weak, free_behind
from services.perception.tracker import RECENT, Tracker
from services.simulator.scene import scene_message
from sim.geometry import quat_from_euler
from sim.objects import load_catalogue
from sim.world import TABLE_TOP, World

POSE = look_at((-1.0, 0.0, 0.45), (-0.3, 0.0, -0.05))  # the Kinect's pose in the benchmarks
CATALOGUE = load_catalogue()


@pytest.fixture(scope="module")
def scene():
    model = KinectModel()
    mirror, world = Mirror(model), World(seed=0)

    def seen(setup, split: bool = True, seed: int = 0):
        """Detections in one noisy frame of the world ``setup(world)`` builds."""
        world.reset(0)
        setup(world)
        world.settle(1.0)
        mirror.rebuild(scene_message(world, "test"))
        _, depth = mirror.render(POSE)
        frame = model.apply(depth, np.random.default_rng(seed))
        settings = dataclasses.replace(PipelineSettings(), split=split)
        return detect(frame, model, POSE, settings)[0]

    yield seen
    mirror.close()
    world.close()


def row(*names: str, x: float = -0.32, gap: float = 0.0):
    """Objects side by side across the table (yaw 0), ``gap`` m between their footprints."""

    def setup(world: World) -> None:
        y = -0.25
        for name in names:
            oid = world.spawn(CATALOGUE[name], 0.0, 0.6)
            lo, hi = world.aabb(oid)
            width = hi[1] - lo[1]
            world.place(oid, x, y + width / 2, 0.0)
            y += width + gap

    return setup


@pytest.mark.parametrize(
    "names",
    [("cylinder-tall-thick", "cylinder-can"), ("ball-apple", "ball-apple"),
     ("ball-huge", "ball-apple", "cup-glass-tall")],
)  # fmt: skip
def test_objects_side_by_side_with_no_gap_are_seen_each_as_its_own(scene, names):
    merged = scene(row(*names), split=False)
    found = scene(row(*names))
    assert len(merged) < len(names)  # DBSCAN alone takes them for fewer objects
    assert len(found) == len(names)
    widths = sorted(max(d.box[4], d.box[5]) for d in found)
    sizes = sorted(max(CATALOGUE[n].extents[:2]) for n in names)
    assert widths == pytest.approx(sizes, abs=0.03)  # each its own size, none of two


@pytest.mark.parametrize("small", ["cup-espresso", "box-cube"])
def test_a_small_object_standing_on_a_box_is_its_own_in_some_frames(scene, small):
    """The crease at a stack's foot is seen at a grazing angle, so the cut holds in some
    frames only (bench_scenes.py's stacked kind: 60-68 % of objects; here 2 and 4 of the
    8 noise draws when written): in at least 2 of 8, its box from the box's top; without
    the cut, in none."""

    def setup(world: World) -> None:
        base = world.spawn(CATALOGUE["box-big"], -0.32, -0.05, 0.0)
        top = world.aabb(base)[1][2]
        spec = CATALOGUE[small]
        world.spawn(spec, -0.32, -0.05, 0.0, z=float(top) + spec.extents[2] / 2 + 0.002)

    def two(split: bool, seed: int) -> bool:
        found = scene(setup, split=split, seed=seed)
        if len(found) != 2:
            return False
        low, high = sorted(found, key=lambda d: d.box[2])
        foot = high.box[2] - high.box[6] / 2
        return abs(foot - (low.box[2] + low.box[6] / 2)) < 0.02 and max(high.box[4:6]) < 0.09

    assert sum(two(True, seed) for seed in range(8)) >= 2
    assert not any(two(False, seed) for seed in range(8))


@pytest.mark.parametrize("name", ["cup-mug", "cup-bowl", "box-wide-flat", "cylinder-disc"])
@pytest.mark.parametrize("seed", [0, 1])
def test_an_object_alone_is_never_cut_in_two(scene, name, seed):
    """Mugs (a handle, an inside), bowls and flat wide tops (seen at a grazing angle, the
    noisiest) are what a looser cut split; none may be cut."""

    def setup(world: World) -> None:
        world.spawn(CATALOGUE[name], -0.30, 0.08, 0.4)

    assert len(scene(setup, seed=seed)) == 1


def test_a_wide_mug_far_off_is_not_cut_across_its_opening(scene):
    """The conformance suite's far spot (x -0.45, yaw 0.8) beside a bowl: links over the
    mug's opening see its inside behind them and are cut, leaving the inner wall a piece of
    its own; a piece whose surface is on balance concave toward the camera (``HOLLOW``) is
    no object's outside and goes back. With the old bound (-0.1) 4 of 10 frames cut it."""

    def setup(world: World) -> None:
        world.spawn(CATALOGUE["cup-bowl"], -0.28, 0.15, 0.3)
        world.spawn(CATALOGUE["cup-mug-wide"], -0.45, -0.15, 0.8)

    assert [len(scene(setup, seed=seed)) for seed in range(8)] == [2] * 8


@pytest.mark.parametrize(("cut", "one"), [(1, True), (5, False)])
def test_a_crease_crossed_by_many_whole_links_is_noise_and_joins_its_pieces(cut, one):
    """Two pieces of 10 points each, 10 links between them (and 9 within each): with 1 of
    the 10 cut (under segment's ``SHARE``) they are one object's face; with 5 of 10, two objects."""
    piece = np.repeat([0, 1], 10)
    within = [(i, i + 1) for i in range(9)] + [(i, i + 1) for i in range(10, 19)]
    pairs = np.array(within + [(i, i + 10) for i in range(10)])
    joined = np.ones(len(pairs), dtype=bool)
    joined[len(within) : len(within) + cut] = False
    out = _join_weak(piece, pairs, joined)
    assert (out == 0).all() if one else (out == piece).all()


def test_a_box_lying_on_its_side_is_seen_lying(scene):
    spec = CATALOGUE["box-tall-thin"]

    def setup(world: World) -> None:
        oid = world.spawn(spec, -0.34, -0.05, 0.0)
        orn = quat_from_euler((math.pi / 2, 0.0, 0.3))
        world.set_pose(oid, (-0.34, -0.05, TABLE_TOP + min(spec.extents) / 2 + 0.002), orn)

    (lying,) = scene(setup)
    assert lying.box[6] < 0.5 * spec.extents[2]
    assert sorted(lying.box[4:7]) == pytest.approx(sorted(spec.extents), abs=0.02)


def test_free_space_behind_a_link_is_what_the_camera_sees_past_its_middle():
    class Pinhole:
        fx = fy = 500.0
        cx, cy = 50.0, 50.0

    depth = np.full((100, 100), 1000, dtype=np.uint16)  # a wall 1 m in front of the camera
    depth[:, 60:] = 0  # no reading there
    a = np.array([[0.0, 0.0, 0.99], [0.0, 0.0, 1.0], [0.0, 0.0, 1.02], [0.05, 0.0, 1.0]])
    b = a + [0.004, 0.0, 0.0]
    free = free_behind(a, b, depth, Pinhole(), np.eye(4))
    assert free[:3] == pytest.approx([0.01, 0.0, -0.02], abs=1e-6)  # before, on, behind
    assert free[3] == math.inf  # its middle falls where the frame has no depth


def test_an_object_knocked_over_keeps_its_track_and_another_size_does_not_take_it():
    tracker = Tracker()
    standing = np.array([-0.35, 0.11, 0.03, 0.0, 0.04, 0.04, 0.16])
    ids, _ = tracker.update([standing])
    assert ids == {0: 1}
    lying = np.array([-0.56, 0.11, -0.03, 0.0, 0.16, 0.04, 0.04])  # 21 cm on, on its side
    ids, absent = tracker.update([lying])
    assert ids == {0: 1} and absent == []
    ball = np.array([-0.56, 0.11, 0.0, 0.0, 0.12, 0.12, 0.12])  # of another size
    ids, absent = tracker.update([ball])
    assert ids == {0: 2} and absent == [1]


def test_an_object_pushed_fallen_and_rolled_far_is_found_again_by_its_extents():
    """26 cm: beyond where the overlap-free score's distance decay still matches (a thin
    box pushed right in the thesis-size run); a track lost long ago does not take a box."""
    tracker = Tracker()
    tracker.update([np.array([-0.26, -0.13, 0.04, 0.0, 0.05, 0.05, 0.18])])
    ids, absent = tracker.update([np.array([-0.26, 0.126, -0.025, 1.5, 0.18, 0.05, 0.05])])
    assert ids == {0: 1} and absent == []
    for _ in range(RECENT + 1):  # gone from view for longer than a behavior takes
        tracker.update([])
    ids, _ = tracker.update([np.array([-0.26, -0.224, -0.025, 0.0, 0.18, 0.05, 0.05])])  # 35 cm
    assert ids == {0: 2}
