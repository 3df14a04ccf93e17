"""Messages of the perception service: tracked objects with their feature vectors.

Boxes and poses are in the robot base frame (m, rad). ``features`` follow the layout served
on ``icub/perception[/<i>]/layout`` (a name per slot; see core/features.py).
"""

from __future__ import annotations

from typing import Annotated

import msgspec

from bus_schema.header import Message
from bus_schema.registry import Port, register
from bus_schema.rpc import Reply, Request


class PerceivedObject(Reply):
    """id: stable across frames; box: x, y, z, theta, dim_x, dim_y, dim_z; presence: 1
    seen (a snapshot: the fraction of its frames that saw it), 0 not (features all 0).
    An object not seen (hidden behind another, knocked out of view) keeps its track:
    ``last_box`` is the box it was last seen with and ``unseen_for`` the frames since
    (both empty / 0 while it is seen)."""

    id: int
    box: list[float]
    features: list[float]
    presence: float
    last_box: list[float] = []
    unseen_for: int = 0


class PerceivedObjects(Message):
    """Per processed Kinect frame: the objects, the frame's own sequence number, and how
    many frames were skipped since the last one (the stream outpaced perception)."""

    SCHEMA = "perception.Objects"
    VERSION = 1
    frame_seq: int
    skipped: int
    objects: list[PerceivedObject]


class Layout(Message):
    SCHEMA = "perception.Layout"
    VERSION = 1
    names: list[str]


class Snapshot(Request, tag="snapshot"):
    """The objects of a settled scene: ``frames`` Kinect frames of sim time >=
    ``min_sim_time`` (-1: now), features averaged per object. ``seed`` >= 0: frame k's noise
    drawn from seed + k, so the same scene gives the same objects (-1: the Kinect's
    running noise)."""

    frames: Annotated[int, msgspec.Meta(ge=1, le=30)] = 1
    min_sim_time: float = -1.0
    seed: Annotated[int, msgspec.Meta(ge=-1, le=2**62)] = -1


class SnapshotReply(Reply):
    sim_time: float
    frames: int
    objects: list[PerceivedObject]


class ResetTracks(Request, tag="reset_tracks"):
    """Forget every tracked object; ids start again from 1 (a new scene)."""


class ResetTracksReply(Reply):
    forgotten: int


PERCEPTION_RPC = register(
    Port(
        name="perception.rpc",
        template="{robot}/perception[/{instance}]/rpc",
        kind="rpc",
        service="perception",
        users=("experiment", "planner", "language"),
        doc="snapshot of a settled scene (averaged over K frames); reset_tracks",
        ops={Snapshot: SnapshotReply, ResetTracks: ResetTracksReply},
    )
)
PERCEPTION_OBJECTS = register(
    Port(
        name="perception.objects",
        template="{robot}/perception[/{instance}]/objects",
        kind="stream",
        service="perception",
        users=("console",),
        doc="tracked objects with boxes and features, per processed frame",
        message=PerceivedObjects,
        congestion="drop",
    )
)
PERCEPTION_LAYOUT = register(
    Port(
        name="perception.layout",
        template="{robot}/perception[/{instance}]/layout",
        kind="queryable",
        service="perception",
        doc="the names of the feature slots",
        message=Layout,
    )
)
