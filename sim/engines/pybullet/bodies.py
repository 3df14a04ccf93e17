"""pybullet bodies of the catalogue's objects: primitives and cups as compound shapes."""

from __future__ import annotations

import pybullet as pb

from sim.objects import ObjectSpec, Part, parts


def create_body(client: int, spec: ObjectSpec, pos, orn, shapes: dict | None = None) -> int:
    """Create the pybullet body of ``spec`` at ``pos``/``orn``; returns the body id.

    ``shapes``: the world's cache of collision and visual shapes per spec (cleared when the
    world is reset). pybullet keeps a removed body's shapes, so a world that spawns and
    removes without a reset grew ~5.6 MB per 1,000 bodies; a body of a spec seen before now
    reuses its shapes, and the first body after a reset is built exactly as before."""
    if spec.shape == "urdf":
        body = pb.loadURDF(spec.path, pos, orn, globalScaling=spec.scale, physicsClientId=client)
    else:
        cached = shapes.get(spec) if shapes is not None else None
        if cached is None:
            cached = _shape_arrays(client, parts(spec), spec.rgba)
            if shapes is not None:
                shapes[spec] = cached
        col, vis = cached
        body = pb.createMultiBody(
            baseMass=spec.mass,
            baseCollisionShapeIndex=col,
            baseVisualShapeIndex=vis,
            basePosition=pos,
            baseOrientation=orn,
            physicsClientId=client,
        )
    # A pushed ball rolls on some 5-15 cm after the hand stops, and a knocked-over cylinder
    # rolls a little, as on a cloth-covered table (with pybullet's near-zero defaults a
    # ball rolled 0.6-1.5 m, off the table every time, and fallen cylinders rolled away).
    pb.changeDynamics(
        body,
        -1,
        lateralFriction=spec.friction,
        rollingFriction=0.004,
        angularDamping=0.3,
        spinningFriction=0.002,
        restitution=0.05,
        physicsClientId=client,
    )
    return body


def _shape_arrays(client: int, shape_parts: list[Part], rgba: list[float]) -> tuple[int, int]:
    kinds = {
        "box": pb.GEOM_BOX,
        "cylinder": pb.GEOM_CYLINDER,
        "sphere": pb.GEOM_SPHERE,
        "mesh": pb.GEOM_MESH,
    }
    col_args: dict[str, list] = {
        k: []
        for k in (
            "shapeTypes",
            "radii",
            "halfExtents",
            "lengths",
            "fileNames",
            "meshScales",
            "collisionFramePositions",
            "collisionFrameOrientations",
        )
    }
    for part in shape_parts:
        col_args["shapeTypes"].append(kinds[part.shape])
        col_args["radii"].append(part.dims[0] if part.shape in ("cylinder", "sphere") else 0.0)
        col_args["halfExtents"].append(list(part.dims) if part.shape == "box" else [0.0] * 3)
        col_args["lengths"].append(part.dims[1] if part.shape == "cylinder" else 0.0)
        col_args["fileNames"].append(part.path)
        col_args["meshScales"].append([part.dims[0]] * 3 if part.shape == "mesh" else [1.0] * 3)
        col_args["collisionFramePositions"].append(list(part.pos))
        col_args["collisionFrameOrientations"].append(list(part.orn))
    if not any(part.shape == "mesh" for part in shape_parts):
        del col_args["fileNames"], col_args["meshScales"]  # empty file names crash pybullet
    col = pb.createCollisionShapeArray(physicsClientId=client, **col_args)
    vis_args = {k: v for k, v in col_args.items() if not k.startswith("collisionFrame")}
    vis = pb.createVisualShapeArray(
        rgbaColors=[rgba] * len(shape_parts),
        visualFramePositions=col_args["collisionFramePositions"],
        visualFrameOrientations=col_args["collisionFrameOrientations"],
        physicsClientId=client,
        **vis_args,
    )
    return col, vis
