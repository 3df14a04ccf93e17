"""``afford novel``: objects the models never saw (thesis Tables 4.7, 4.9), over the bus.

Each object is spawned alone on a reset table (primitives not in the catalogue, and a
mesh from pybullet's data folder), perceived by the Kinect (a perception snapshot), and
classified by the concept service's noun and adjective models; then its predicted
affordances are checked by acting on it: each behavior once, on the object put back at the
same pose, the tutor's label beside the affordance predictor's (``check_affordances``). The
answers, with the simulator's ground truth, go to ``<data_dir>/novel.json`` for the report.
"""

from __future__ import annotations

import sys
from pathlib import Path

import msgspec
import zenoh

from afford.experiment.collector import workers
from afford.report import inputs
from afford.report.inputs import Check, Novel, NovelFile, NovelSummary, NovelTruth, Placed, Tally
from bus_schema.sim import BEHAVIORS, Body, ObjectInfo
from core.matching import nearest
from core.vocabulary import NOUNS
from services.common.client import Client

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


#: pybullet's duck_vhacd.obj spans 1.65 x 1.55 x 1.16 of its units: at the 0.7 once used
#: it was a metre wide and perception's table-top segmentation saw no object in it. At 0.06
#: it is 9.9 x 9.3 x 7.0 cm, the size of the catalogue's objects (its own URDF uses 0.05).
#: The mesh's up is its y axis, so on the table the duck lies on its side.
DUCK_SCALE = 0.06
POSE = (-0.30, 0.0, 0.3)  # x, y, yaw: in reach of every behavior of both hands


def mesh_object() -> dict | None:
    """A mesh object (pybullet's duck), when pybullet's data folder has it."""
    try:
        import pybullet_data
    except ImportError:
        return None
    path = Path(pybullet_data.getDataPath()) / "duck_vhacd.obj"
    if not path.exists():
        return None
    return {
        "label": "mesh-duck",
        "shape": "mesh",
        "path": str(path),
        "scale": DUCK_SCALE,
        "mass": 0.1,
    }


def noun_of(label: str) -> str:
    """The noun a person would use for a novel primitive (its label's first word), or ''
    for a shape that is none of the four (the duck): the simulator names only the
    catalogue's objects."""
    first = label.split("-")[0]
    return first if first in NOUNS else ""


def put(bus: Client, body: Body, seed: int) -> tuple[ObjectInfo, float]:
    """A fresh world (seeded) with ``body`` alone at ``POSE``, settled: the simulator's
    object and the sim time it settled at."""
    x, y, yaw = POSE
    bus.sim.reset(seed=seed)
    bus.perception.reset_tracks()
    spawned = bus.sim.spawn(x=x, y=y, yaw=yaw, body=body).object
    return spawned, bus.sim.settle(max_time=2.0).sim_time


def check_affordances(bus: Client, body: Body, prediction, seed: int) -> dict[str, Check]:
    """Each behavior acted once on ``body`` put back at ``POSE`` (a fresh world each): per
    behavior the predictor's effect (``prediction``: the affordance service's reply), its
    probability, and the tutor's label of what happened."""
    out = {}
    for k, behavior in enumerate(BEHAVIORS):
        spawned, _ = put(bus, body, seed + k)
        act = bus.sim.act(behavior=behavior, object=spawned.id, timeout=120)
        bus.sim.settle(max_time=2.0)
        probabilities = prediction.behaviors[behavior]
        best = max(range(len(probabilities)), key=lambda i: probabilities[i])
        out[behavior] = Check(
            predicted=prediction.effects[best],
            probability=float(probabilities[best]),
            observed=act.effect,
        )
    return out


def classify_novel(
    session: zenoh.Session,
    robot: str,
    instance: str | None = None,
    only: set[str] | None = None,
    act: bool = True,
) -> list[Novel]:
    """Every novel object (``only``: those labels) seen, classified and, with ``act``, its
    predicted affordances checked by acting; one entry per object perception saw."""
    bus = Client(session, robot, instance)
    objects = list(NOVEL)
    mesh = mesh_object()
    if mesh is not None:
        objects.append(mesh)
    if only is not None:
        unknown = only - {spec["label"] for spec in objects}
        if unknown:
            raise ValueError(f"no novel object {sorted(unknown)}")
        objects = [spec for spec in objects if spec["label"] in only]
    out = []
    for k, spec in enumerate(objects):
        body = msgspec.convert({k: v for k, v in spec.items() if k != "label"}, Body)
        spawned, t0 = put(bus, body, 1000 + k)
        x, y, yaw = POSE
        snap = bus.perception.snapshot(frames=2, min_sim_time=t0, timeout=120).objects
        seen = nearest([o for o in snap if o.presence > 0], (x, y), within=None)
        if seen is None:
            print(f"novel object {spec['label']}: not seen by perception", file=sys.stderr)
            continue
        answer = bus.concept.classify(features=seen.features, timeout=60)
        entry = Novel(
            name=spec["label"],
            spec=Placed(x=x, y=y, yaw=yaw, body=body),
            truth=NovelTruth(noun=noun_of(spec["label"]), adjectives=spawned.adjectives),
            targets=answer.targets,
            a8=answer.a8,
        )
        for name, guess in answer.targets.get("noun", {}).items():
            print(f"novel {spec['label']:<18} noun ({name}): {guess.label} "
                  f"({100 * guess.confidence:.0f} %)")  # fmt: skip
        if act:
            prediction = bus.affordance.predict(features=seen.features, timeout=60)
            entry.affordances = check_affordances(bus, body, prediction, 2000 + 10 * k)
            right = sum(a.predicted == a.observed for a in entry.affordances.values())
            print(
                f"novel {spec['label']:<18} affordances: {right} of {len(BEHAVIORS)} "
                "predicted effects happened"
            )
        out.append(entry)
    return out


def affordance_summary(
    objects: list[Novel], majority: dict[str, str] | None = None
) -> NovelSummary:
    """Over the objects acted on: predicted effects that happened, per behavior and in
    all; with ``majority`` (behavior -> the effect it had most often in the training run),
    the baseline that always guesses that effect, scored on the same acts (else None)."""
    per = {}
    for behavior in BEHAVIORS:
        acts = [e.affordances[behavior] for e in objects if behavior in e.affordances]
        per[behavior] = Tally(
            right=sum(a.predicted == a.observed for a in acts),
            total=len(acts),
            majority=sum(majority.get(behavior) == a.observed for a in acts) if majority else None,
        )
    return NovelSummary(
        right=sum(t.right for t in per.values()),
        total=sum(t.total for t in per.values()),
        majority=sum(t.majority for t in per.values()) if majority else None,
        per_behavior=per,
    )


def majority_effects(bus: Client) -> dict[str, str]:
    """Per behavior the effect it had most often in the predictor's training run."""
    behaviors = bus.affordance.info(timeout=30).behaviors
    return {b: next(iter(meta.labels)) for b, meta in behaviors.items() if meta.labels}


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
    instance = calibrated_worker(session, config)
    objects = classify_novel(session, config.robot, instance)
    path = Path(config.data_dir) / "novel.json"
    summary = affordance_summary(objects, majority_effects(Client(session, config.robot)))
    inputs.write(path, NovelFile(objects=objects, affordances=summary))
    baseline = ""
    if summary.majority is not None:
        baseline = f" (each behavior's most frequent effect: {summary.majority})"
    print(
        f"{len(objects)} novel objects classified, {summary.right} of "
        f"{summary.total} predicted effects happened{baseline}: {path}"
    )
    return 0 if objects else 1
