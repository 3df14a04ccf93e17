"""The CPU ray caster (services/kinect/raycast.py) and the URDF kinematics it poses the
robot with (core/urdf.py): depths against closed-form geometry, the pixel convention of
the intrinsics, occlusion, colours, and link poses against pybullet's."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from bus_schema.sim import Pose, Scene, SceneBody, StateMsg
from core.urdf import Urdf, pose_matrix
from services.common.bus import make_header
from services.kinect.mirror import Mirror
from services.kinect.model import KinectModel, look_at
from services.kinect.raycast import Raycaster, Shape, load_obj
from sim.robot_model import URDF

MODEL = KinectModel()
FORWARD = np.eye(4)  # a camera at the origin looking along +z (its optical frame = robot's)


def at(x: float, y: float, z: float) -> np.ndarray:
    return pose_matrix((x, y, z), (0.0, 0.0, 0.0, 1.0))


def pixel_ray(u: int, v: int) -> np.ndarray:
    return np.array([(u - MODEL.cx) / MODEL.fx, (v - MODEL.cy) / MODEL.fy, 1.0])


def test_a_board_facing_the_camera_reads_its_distance_everywhere_it_covers():
    board = Shape("box", (0.5, 0.4, 0.01), (0.5, 0.5, 0.5))
    rgb, depth = Raycaster(MODEL).render(FORWARD, [(board, at(0.0, 0.0, 2.0))])
    seen = np.isfinite(depth)
    assert np.allclose(depth[seen], 1.99, atol=1e-5)  # the near face, along the optical axis
    # the board spans x in [-0.5, 0.5] m at 1.99 m: columns whose ray lands inside it
    xs = (np.arange(MODEL.width) - MODEL.cx) / MODEL.fx * 1.99
    assert np.array_equal(seen[240], np.abs(xs) <= 0.5)
    assert rgb[240, 320].tolist() == [128, 128, 128]  # grey, lit head on


def test_a_sphere_and_a_cylinder_read_their_surfaces():
    r = 0.1
    ball = Shape("sphere", (r,), (1.0, 0.0, 0.0))
    _, depth = Raycaster(MODEL).render(FORWARD, [(ball, at(0.0, 0.0, 1.5))])
    assert depth[240, 320] == pytest.approx(1.5 - r, abs=1e-4)  # its near pole (off by
    # under a pixel: the intrinsics' centre is at 319.5, 239.5)
    u = 320 + 25  # the ball spans 38 px either side of the centre
    ray = pixel_ray(u, 240)
    t = np.roots([ray @ ray, -2 * ray @ [0, 0, 1.5], 1.5**2 - r**2]).min()
    assert depth[240, u] == pytest.approx(t, rel=1e-5)
    upright = pose_matrix((0.0, 0.0, 1.0), pb.getQuaternionFromEuler((np.pi / 2, 0, 0)))
    can = Shape("cylinder", (0.05, 0.1), (0.0, 1.0, 0.0))  # axis along the camera's y
    _, depth = Raycaster(MODEL).render(FORWARD, [(can, upright)])
    ray = pixel_ray(300, 240)  # a ray left of the axis, at the cylinder's mid height
    t = np.roots([ray[0] ** 2 + ray[2] ** 2, -2 * ray[2], 1.0 - 0.05**2]).min()
    assert depth[240, 300] == pytest.approx(t, rel=1e-5)
    assert np.isfinite(depth[240 + 50, 320])  # 5 cm down its side, still on it
    assert not np.isfinite(depth[240 + 70, 320])  # 7 cm down, past its end (0.1 m at 0.95 m)


def test_the_nearer_shape_hides_the_farther_and_gives_its_colour():
    near = Shape("box", (0.1, 0.1, 0.1), (0.0, 0.0, 1.0))
    far = Shape("box", (1.0, 1.0, 0.1), (1.0, 1.0, 0.0))
    for order in ([near, far], [far, near]):
        poses = {id(near): at(0, 0, 1.0), id(far): at(0, 0, 3.0)}
        rgb, depth = Raycaster(MODEL).render(FORWARD, [(s, poses[id(s)]) for s in order])
        assert depth[240, 320] == pytest.approx(0.9, abs=1e-5)
        assert rgb[240, 320, 2] > 200 and rgb[240, 320, 0] == 0  # blue in front
        assert depth[240, 150] == pytest.approx(2.9, abs=1e-4) and rgb[240, 150, 0] > 200


def test_a_mesh_is_hit_where_its_triangles_are(tmp_path):
    obj = tmp_path / "square.obj"  # a 0.4 m square in z = 0, as two triangles of one quad
    obj.write_text("v -0.2 -0.2 0\nv 0.2 -0.2 0\nv 0.2 0.2 0\nv -0.2 0.2 0\nf 1 2 3 4\n")
    triangles = load_obj(str(obj), 1.0)
    assert triangles.shape == (2, 3, 3)
    square = Shape("mesh", (), (0.2, 0.8, 0.2), triangles)
    _, depth = Raycaster(MODEL).render(FORWARD, [(square, at(0.0, 0.0, 1.0))])
    seen = np.isfinite(depth)
    assert np.allclose(depth[seen], 1.0, atol=1e-5)
    xs = (np.arange(MODEL.width) - MODEL.cx) / MODEL.fx
    assert np.array_equal(seen[240], np.abs(xs) <= 0.2)


def test_behind_the_camera_nothing_is_drawn():
    box = Shape("box", (0.1, 0.1, 0.1), (1.0, 1.0, 1.0))
    _, depth = Raycaster(MODEL).render(FORWARD, [(box, at(0.0, 0.0, -1.0))])
    assert not np.isfinite(depth).any()


def test_urdf_link_poses_and_visuals_are_pybullets():
    urdf = Urdf(URDF)
    client = pb.connect(pb.DIRECT)
    try:
        robot = pb.loadURDF(str(URDF), useFixedBase=True, physicsClientId=client)
        names = {}
        for j in range(pb.getNumJoints(robot, physicsClientId=client)):
            info = pb.getJointInfo(robot, j, physicsClientId=client)
            names[info[1].decode()] = (j, info[2], info[12].decode())
        rng = np.random.default_rng(0)
        angles = {n: float(rng.uniform(-0.6, 0.6)) for n, (_, kind, _) in names.items()
                  if kind != pb.JOINT_FIXED}  # fmt: skip
        for name, angle in angles.items():
            pb.resetJointState(robot, names[name][0], angle, physicsClientId=client)
        poses = urdf.link_poses(angles)
        for j, _, link in names.values():
            state = pb.getLinkState(robot, j, computeForwardKinematics=True,
                                    physicsClientId=client)  # fmt: skip
            ours = poses[link]
            assert np.allclose(ours[:3, 3], state[4], atol=1e-6), link
            assert np.allclose(ours, pose_matrix(state[4], state[5]), atol=1e-6), link
        theirs = pb.getVisualShapeData(robot, physicsClientId=client)
    finally:
        pb.disconnect(client)
    kinds = {pb.GEOM_BOX: "box", pb.GEOM_SPHERE: "sphere", pb.GEOM_CYLINDER: "cylinder"}
    assert sorted(v.kind for v in urdf.visuals) == sorted(kinds[v[2]] for v in theirs)
    ours, pybullets = (np.array(sorted(c)) for c in ([v.rgba[:3] for v in urdf.visuals],
                                                      [v[7][:3] for v in theirs]))  # fmt: skip
    assert np.allclose(ours, pybullets, atol=1e-6)


def test_the_mirrored_robot_is_where_the_kinematics_puts_it():
    mirror = Mirror(MODEL)
    robot = SceneBody(id=0, kind="robot", name="icub", color=[], parts=[], path=str(URDF),
                      scale=1.0, pose=Pose(pos=[0, 0, 0], orn=[0, 0, 0, 1]))  # fmt: skip
    mirror.rebuild(Scene(header=make_header(Scene, 0, "test"), bodies=[robot]))
    camera = look_at((-1.0, 0.0, 0.45), (-0.3, 0.0, -0.05))
    _, still = mirror.render(camera)
    joints = {"r_elbow": 1.5, "l_elbow": 1.5}
    header = make_header(StateMsg, 1, "test", sim_time=1.0)
    mirror.update(StateMsg(header=header, objects=[], joints=joints))
    _, moved = mirror.render(camera)
    assert mirror.sim_time == 1.0
    assert np.isfinite(still).sum() > 5000  # the robot's body is in view
    changed = np.isfinite(still) != np.isfinite(moved)
    assert changed.sum() > 200  # the forearms swung
