"""The scene description of a world: what another process needs to rebuild it, and the
poses and joint angles that move it (the scene and state streams' contents)."""

from __future__ import annotations

from bus_schema import sim as msg
from services.common.bus import make_header
from sim.objects import parts
from sim.robot_model import URDF
from sim.world import World


def scene_bodies(world: World) -> list[msg.SceneBody]:
    """Every body of the world as a SceneBody: the robot (its URDF), the scenery boxes,
    the objects with their primitive parts (a URDF object by its path)."""
    bodies = [
        msg.SceneBody(
            id=0,
            kind="robot",
            name="icub_upper_body",
            color=[],
            parts=[],
            path=str(URDF),
            scale=1.0,
            pose=msg.Pose(pos=[0.0, 0.0, 0.0], orn=[0.0, 0.0, 0.0, 1.0]),
        )
    ]
    for name, size, pos, orn in world.scenery():
        half = [s / 2 for s in size]
        part = msg.BoxPart(half=half, pos=[0.0] * 3, orn=[0.0, 0.0, 0.0, 1.0])
        bodies.append(
            msg.SceneBody(
                id=0,
                kind="scenery",
                name=name,
                color=world.scenery_colors[name],
                parts=[part],
                path="",
                scale=1.0,
                pose=msg.Pose(pos=pos, orn=orn),
            )
        )
    for oid, body in world.bodies.items():
        spec = body.spec
        prims = [] if spec.shape == "urdf" else [scene_part(p) for p in parts(spec)]
        pos, orn = world.pose(oid)
        bodies.append(
            msg.SceneBody(
                id=oid,
                kind="object",
                name=spec.name,
                color=spec.rgba,
                parts=prims,
                path=spec.path if spec.shape == "urdf" else "",
                scale=spec.scale,
                pose=msg.Pose(pos=pos.tolist(), orn=orn.tolist()),
            )
        )
    return bodies


def object_poses(world: World) -> list[msg.ObjectPose]:
    """Every object's pose now (its centre of mass's, as every engine gives it)."""
    out = []
    for oid in world.bodies:
        pos, orn = world.pose(oid)
        out.append(msg.ObjectPose(id=oid, pos=pos.tolist(), orn=orn.tolist()))
    return out


def scene_message(world: World, source: str, seq: int = 0) -> msg.Scene:
    """The world's scene as the scene stream carries it (for a renderer fed in-process)."""
    header = make_header(msg.Scene, seq, source, world.time)
    return msg.Scene(header=header, bodies=scene_bodies(world))


def state_message(world: World, source: str, seq: int = 0) -> msg.StateMsg:
    """The world's poses and joint angles now, as the state stream carries them."""
    header = make_header(msg.StateMsg, seq, source, world.time)
    return msg.StateMsg(header=header, objects=object_poses(world), joints=world.joint_angles())


def scene_part(part) -> msg.ScenePart:
    """A primitive of ``sim.objects.parts`` (positional dims: box half extents, cylinder
    radius and length, sphere radius, mesh scale) as the scene's tagged part."""
    pos, orn, dims = list(part.pos), list(part.orn), part.dims
    if part.shape == "box":
        return msg.BoxPart(half=list(dims), pos=pos, orn=orn)
    if part.shape == "cylinder":
        return msg.CylinderPart(radius=dims[0], length=dims[1], pos=pos, orn=orn)
    if part.shape == "sphere":
        return msg.SpherePart(radius=dims[0], pos=pos, orn=orn)
    if part.shape == "mesh":
        return msg.MeshPart(path=part.path, scale=dims[0], pos=pos, orn=orn)
    raise ValueError(f"no scene part for a {part.shape!r} primitive")
