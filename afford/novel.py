"""``afford novel``: objects the models never saw (thesis Tables 4.7, 4.9), over the bus.

Each object is spawned alone on a reset table (primitives not in the catalogue, and a
mesh from pybullet's data folder), perceived by the Kinect (a perception snapshot), and
classified by the concept service's noun and adjective models. The answers, with the
simulator's ground truth, go to ``<data_dir>/novel.json`` for the report.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import msgspec
import zenoh

from bus_schema.sim import Body
from core.matching import nearest
from services.common.client import Client
from services.experiment.collect import workers

NOVEL = [
    {"label": "box-slab-upright", "shape": "box", "size": [0.09, 0.045, 0.14], "mass": 0.15},
    {"label": "ball-grapefruit", "shape": "sphere", "radius": 0.048, "mass": 0.12},
    {"label": "cylinder-candle", "shape": "cylinder", "radius": 0.022, "height": 0.15,
     "mass": 0.08},
    {"label": "box-carton", "shape": "box", "size": [0.065, 0.065, 0.19], "mass": 0.2},
    {"label": "box-tray", "shape": "box", "size": [0.15, 0.10, 0.035], "mass": 0.12},
    {"label": "cup-teacup", "shape": "cup", "radius": 0.042, "height": 0.07, "handle": True,
     "mass": 0.1},
    {"label": "box-die", "shape": "box", "size": [0.035, 0.035, 0.035], "mass": 0.03},
    {"label": "cup-beaker", "shape": "cup", "radius": 0.032, "height": 0.12, "handle": True,
     "mass": 0.1},
]  # fmt: skip


def mesh_object() -> dict | None:
    """A mesh object (pybullet's duck), when pybullet's data folder has it."""
    try:
        import pybullet_data
    except ImportError:
        return None
    path = Path(pybullet_data.getDataPath()) / "duck_vhacd.obj"
    if not path.exists():
        return None
    return {"label": "mesh-duck", "shape": "mesh", "path": str(path), "scale": 0.7, "mass": 0.1}


def classify_novel(session: zenoh.Session, robot: str, instance: str | None = None) -> list:
    bus = Client(session, robot, instance)
    objects = list(NOVEL)
    mesh = mesh_object()
    if mesh is not None:
        objects.append(mesh)
    out = []
    for k, spec in enumerate(objects):
        bus.sim.reset(seed=1000 + k)
        bus.perception.reset_tracks()
        body = msgspec.convert({k: v for k, v in spec.items() if k != "label"}, Body)
        spawned = msgspec.to_builtins(bus.sim.spawn(x=-0.30, y=0.0, yaw=0.3, body=body).object)
        request = {"x": -0.30, "y": 0.0, "yaw": 0.3, "body": msgspec.to_builtins(body)}
        t0 = bus.sim.settle(max_time=2.0).sim_time
        snap = bus.perception.snapshot(frames=2, min_sim_time=t0, timeout=120).objects
        seen = nearest([o for o in snap if o.presence > 0], (-0.30, 0.0), within=None)
        if seen is None:
            print(f"novel object {spec['label']}: not seen by perception", file=sys.stderr)
            continue
        answer = msgspec.to_builtins(bus.concept.classify(features=seen.features, timeout=60))
        out.append(
            {
                "name": spec["label"],
                "spec": request,
                "truth": {"noun": spawned.get("noun", ""),
                          "adjectives": spawned.get("adjectives", {})},
                "targets": answer["targets"],
                "a8": answer["a8"],
            }
        )  # fmt: skip
        for name, guess in answer["targets"].get("noun", {}).items():
            print(f"novel {spec['label']:<18} noun ({name}): {guess['label']} "
                  f"({100 * guess['confidence']:.0f} %)")  # fmt: skip
    return out


def first_worker(session: zenoh.Session, config) -> str | None:
    """``AFFORD_WORKER`` when set, else the first live worker (None: the unscaled one)."""
    if config.worker:
        return config.worker
    live = workers(session, config.robot)
    return live[0] if live else None


def calibrated_worker(session: zenoh.Session, config) -> str | None:
    """``first_worker``, its Kinect calibrated first (perception refuses to see without a
    calibration, and a stack just brought up has none): a few seconds. The scene is reset
    first (arms parked, the table empty), as the experiment calibrates: an arm left where
    a behavior ended, or an object before the markers, gave a 15 cm rms fit."""
    instance = first_worker(session, config)
    bus = Client(session, config.robot, instance)
    bus.sim.reset(seed=0)
    rms = bus.calibration.calibrate(timeout=180).rms
    print(f"calibrated the Kinect of {instance or 'main'}: rms {1000 * rms:.1f} mm")
    if rms > 0.01:
        raise RuntimeError(f"the Kinect's calibration is off (rms {1000 * rms:.0f} mm > 10 mm)")
    return instance


def cmd_novel(session: zenoh.Session, config) -> int:
    objects = classify_novel(session, config.robot, calibrated_worker(session, config))
    path = Path(config.data_dir) / "novel.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps({"objects": objects}, indent=1))
    tmp.replace(path)
    print(f"{len(objects)} novel objects classified: {path}")
    return 0 if objects else 1
