"""The odd-one-out game (thesis 5.1) on seeded scenes with a known odd object, over the bus.

    afford up && python benchmarks/bench_odd_one_out.py [--scenes 40] [--seed 0] [--json F]

(``--json data/odd_one_out.json``, or any ``data/odd_one_out*.json``: the report shows
each, with the word models that named the objects.)

Needs a stack with learned models (`afford collect --full && afford learn`). Each scene is
3-5 catalogue objects on a reset table, two rows in front of the robot (x -0.28 / -0.42 m,
y spread over -0.2 .. 0.2 m, seeded yaws), with one odd object by construction:

- by noun (half the scenes): 2-4 objects of one noun and one of another;
- by adjective (the other half): 2-4 objects of one noun alike in all three adjective
  pairs, and one of the same noun that differs from them in exactly one pair.

The truth is the catalogue's (the simulator's nouns and adjectives), never shown to the
robot: the language service's ``odd_one_out`` op names the odd object from what perception
sees and the concept and affordance models make of it. The objects are the experiment's
(seen in training, at new poses); the two widest boxes (over 14 cm) are left out, as
neighbours would touch. A scene where perception does not see every object counts as a
miss. Prints the accuracy per kind and in all with 95 % Wilson intervals and the chance
level (1 / the number of objects), as ``name value`` lines, and one ask transcript.
"""

from __future__ import annotations

import argparse
import datetime
import itertools
import sys
from pathlib import Path

import numpy as np
from scipy.stats import binomtest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.experiment.novel import calibrated_worker  # noqa: E402
from afford.report import inputs  # noqa: E402
from afford.report.inputs import OddOneOutRuns, OddOneOutScore  # noqa: E402
from afford.stack.launcher import LauncherConfig  # noqa: E402
from bus_schema.errors import RpcError  # noqa: E402
from core.vocabulary import PAIRS  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from services.common.config import load_config  # noqa: E402

WIDEST = 0.14  # m: wider objects are left out (neighbours would touch)


def profile(entry) -> tuple[str, ...]:
    return (entry.noun, *(entry.adjectives[p] for p in PAIRS))


def noun_scene(rng, catalogue, k: int) -> tuple[list, int]:
    nouns = sorted({e.noun for e in catalogue})
    common, other = rng.choice(nouns, 2, replace=False)
    mine = [e for e in catalogue if e.noun == common]
    odd = [e for e in catalogue if e.noun == other]
    if len(mine) < k - 1:
        return [], -1
    objects = [mine[i] for i in rng.choice(len(mine), k - 1, replace=False)]
    objects.append(odd[int(rng.integers(len(odd)))])
    return objects, k - 1


def adjective_scenes(catalogue) -> list[tuple[list, object]]:
    """Every (group alike in noun and adjectives, an object differing in one pair)."""
    groups: dict[tuple, list] = {}
    for e in catalogue:
        groups.setdefault(profile(e), []).append(e)
    out = []
    for key, members in groups.items():
        if len(members) < 2:
            continue
        for e in catalogue:
            other = profile(e)
            if other[0] == key[0] and sum(a != b for a, b in zip(key, other, strict=True)) == 1:
                out.append((members, e))
    return out


def adjective_scene(rng, options, k: int) -> tuple[list, int]:
    fitting = [(m, e) for m, e in options if len(m) >= k - 1]
    if not fitting:
        return [], -1
    members, odd = fitting[int(rng.integers(len(fitting)))]
    objects = [members[i] for i in rng.choice(len(members), k - 1, replace=False)]
    return [*objects, odd], k - 1


def poses(rng, k: int) -> list[tuple[float, float, float]]:
    ys = np.linspace(-0.2, 0.2, k)
    return [(-0.28 if i % 2 == 0 else -0.42, float(y), float(rng.uniform(-np.pi, np.pi)))
            for i, y in enumerate(ys)]  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args()
    config = load_config(LauncherConfig, "launcher")
    session = open_session(config.router)
    try:
        instance = calibrated_worker(session, config)
        bus = Client(session, config.robot, instance)
        language = Client(session, config.robot).language
        catalogue = [e for e in bus.sim.catalogue().objects if max(e.extents[:2]) <= WIDEST]
        options = adjective_scenes(catalogue)
        rng = np.random.default_rng(args.seed)
        results = {"noun": [], "adjective": []}
        chance = {"noun": [], "adjective": []}
        transcript, naming = "", {}
        for n, kind in zip(range(args.scenes), itertools.cycle(("noun", "adjective"))):
            k = int(rng.integers(3, 6))
            objects, odd = [], -1
            while not objects:
                if kind == "noun":
                    objects, odd = noun_scene(rng, catalogue, k)
                else:
                    objects, odd = adjective_scene(rng, options, k)
                k = k if objects else max(3, k - 1)
            order = rng.permutation(len(objects))  # the odd one anywhere in the rows
            objects = [objects[i] for i in order]
            odd = int(np.flatnonzero(order == odd)[0])
            bus.sim.reset(seed=args.seed * 1000 + n)
            bus.perception.reset_tracks()
            ids = [
                bus.sim.spawn(name=e.name, x=x, y=y, yaw=yaw).object.id
                for e, (x, y, yaw) in zip(objects, poses(rng, len(objects)), strict=True)
            ]
            bus.sim.settle(max_time=2.0)
            try:
                reply = language.odd_one_out(objects=ids, timeout=120)
                named, answer, naming = reply.odd, reply.answer, reply.naming
            except RpcError as exc:  # perception did not see them all
                named, answer = -1, f"({exc.code}: {exc.message})"
            right = named == ids[odd]
            results[kind].append(right)
            chance[kind].append(1.0 / len(objects))
            names = ", ".join(f"{i}: {e.name}" for i, e in zip(ids, objects, strict=True))
            verdict = "right" if right else "wrong"
            print(f"scene {n} ({kind}, {len(objects)} objects; {names}) odd {ids[odd]}, "
                  f"named {named}: {verdict}; {answer}", file=sys.stderr)  # fmt: skip
            if not transcript and right:
                text = "which one is the odd one out?"
                said = language.ask(text=text, timeout=120).answer
                transcript = f'$ afford ask "{text}"\n{said}'
        scores = {}
        print(f"naming {naming.get('noun', '?')} {naming.get('adjective', '?')}")
        for kind in ("noun", "adjective", "all"):
            hits = (results["noun"] + results["adjective"]) if kind == "all" else results[kind]
            odds = (chance["noun"] + chance["adjective"]) if kind == "all" else chance[kind]
            ci = binomtest(sum(hits), len(hits)).proportion_ci(0.95, method="wilson")
            lo, hi = ci.low, ci.high
            print(f"odd_one_out_{kind} {sum(hits)}/{len(hits)} "
                  f"({100 * sum(hits) / max(1, len(hits)):.0f} %, 95 % {100 * lo:.0f}-"
                  f"{100 * hi:.0f} %; chance {100 * np.mean(odds):.0f} %)")  # fmt: skip
            scores[kind] = OddOneOutScore(right=int(sum(hits)), scenes=len(hits),
                                    chance=float(np.mean(odds)))  # fmt: skip
        print(transcript)
        if args.json:
            figures = OddOneOutRuns(
                measured=datetime.date.today().isoformat(),
                command=" ".join(["python benchmarks/bench_odd_one_out.py", *sys.argv[1:]]),
                naming=naming,
                transcript=transcript,
                **scores,
            )
            inputs.write(Path(args.json), figures)
        return 0
    finally:
        close_session(session, config.close_timeout)


if __name__ == "__main__":
    sys.exit(main())
