"""Do the words for an object stay put while other objects are pushed? Over the bus.

    afford up && python benchmarks/bench_names.py [--objects 5] [--snapshots 20] [--seeds 3]
                                                   [--first-seed 0] [--json data/names.json]

Needs a stack with learned models (`afford collect --full && afford learn`). Per scene seed:
a reset table with ``--objects`` catalogue objects (seeded, none wider than 12 cm) in a row
in front of the robot (x -0.30 m, 12 cm apart, seeded yaws); then ``--snapshots`` times: the
language service is asked "what is object K?" for every object, and one object (seeded) is
pushed or pulled (seeded behavior) and put back where it stood, so the next look is a new
snapshot of a table where the others did not move unless the push knocked them.

Per (object, snapshot) after the first, the object's noun and adjectives (the likeliest
word of each, from the reply's ``objects``) are compared with those of the snapshot before:
"kept" when the same; and so is the description the answer says ("probably a round short
box or cup": the words hedged by the language's rule), a stricter count. Objects moved
since then (the one pushed, or one the push knocked more than 1 cm, by the simulator's
poses: the benchmark's truth, never the robot's) are counted apart. Prints ``name value``
lines: kept among the unmoved and among the moved (labels, descriptions), the answers that
say the robot cannot see the object clearly, and one transcript.
"""

from __future__ import annotations

import argparse
import datetime
import re
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.experiment.novel import calibrated_worker  # noqa: E402
from afford.report import inputs  # noqa: E402
from afford.report.inputs import Kept, NamesKept  # noqa: E402
from afford.stack.launcher import LauncherConfig  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from services.common.config import load_config  # noqa: E402

WIDEST = 0.12  # m: wider objects are left out (12 cm apart, neighbours would touch)
SPACING = 0.12
BEHAVIORS = ("push-left", "push-right", "push-forward", "pull")
WORDS = re.compile(r"^Object \d+ is (.*?) \(")


def words_of(answer: str) -> str:
    """The description in an answer to "what is object K?" ("" when it gives none)."""
    found = WORDS.match(answer)
    return found.group(1) if found else ""


def report(kept: dict[str, list], stale: int, transcript: list[str], path: str | None) -> None:
    """Print the figures (and write them as JSON to ``path``)."""
    counts = {}
    for how, hits in kept.items():
        share = 100 * float(np.mean(hits)) if hits else float("nan")
        print(f"names_kept_{how} {sum(hits)}/{len(hits)} ({share:.1f} %)")
        counts[how] = Kept(kept=int(sum(hits)), of=len(hits))
    print(f"answers_not_seen_clearly {stale}")
    print("\n".join(transcript))
    if path:
        figures = NamesKept(
            measured=datetime.date.today().isoformat(),
            command=" ".join(["python benchmarks/bench_names.py", *sys.argv[1:]]),
            not_seen_clearly=stale,
            transcript="\n".join(transcript),
            **counts,
        )
        inputs.write(Path(path), figures)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=5)
    parser.add_argument("--snapshots", type=int, default=20)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--first-seed", type=int, default=0, help="scene seeds from this one")
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args()
    config = load_config(LauncherConfig, "launcher")
    session = open_session(config.router)
    kept = {"unmoved": [], "moved": [], "unmoved_description": [], "moved_description": []}
    stale, transcript = 0, []
    try:
        instance = calibrated_worker(session, config)
        bus = Client(session, config.robot, instance)
        language = Client(session, config.robot).language
        catalogue = [e for e in bus.sim.catalogue().objects if max(e.extents[:2]) <= WIDEST]
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            rng = np.random.default_rng(seed)
            picked = [catalogue[i] for i in rng.choice(len(catalogue), args.objects, False)]
            bus.sim.reset(seed=seed)
            ys = (np.arange(args.objects) - (args.objects - 1) / 2) * SPACING
            ids = [
                bus.sim.spawn(
                    name=e.name, x=-0.30, y=float(y), yaw=float(rng.uniform(-1, 1))
                ).object.id
                for e, y in zip(picked, ys, strict=True)
            ]
            bus.sim.settle(max_time=2.0)
            before: dict[int, tuple] = {}
            last: dict[int, tuple] = {}
            pushed = None
            for shot in range(args.snapshots):
                now = {o.id: tuple(o.pose.pos[:2]) for o in bus.sim.objects().objects}
                moved = {k for k in last if np.hypot(now[k][0] - last[k][0],
                                                     now[k][1] - last[k][1]) > 0.01}  # fmt: skip
                moved |= {pushed} if pushed is not None else set()
                for k in ids:
                    reply = language.ask(text=f"what is object {k}?", timeout=120)
                    answer = reply.answer
                    named = next((o for o in reply.objects if o.id == k), None)
                    labels = (named.noun, tuple(sorted(named.adjectives.items()))) if named else ()
                    said = (labels, words_of(answer))
                    stale += "cannot see it clearly" in answer
                    if k in before:
                        how = "moved" if k in moved else "unmoved"
                        kept[how].append(said[0] == before[k][0])
                        kept[f"{how}_description"].append(said[1] == before[k][1])
                        if said != before[k]:
                            print(f"seed {seed} snapshot {shot} object {k} ({how}): "
                                  f"{before[k][1]!r} -> {said[1]!r}; {answer}",
                                  file=sys.stderr)  # fmt: skip
                    before[k] = said
                    if seed == args.first_seed and shot < 2:
                        transcript.append(f"> what is object {k}?\n{answer}")
                last = now
                pushed = int(rng.choice(ids))
                behavior = str(rng.choice(BEHAVIORS))
                effect = bus.sim.act(behavior=behavior, object=pushed, timeout=120).effect
                bus.sim.settle(max_time=2.0)
                bus.sim.place(object=pushed, x=now[pushed][0], y=now[pushed][1])  # put back
                bus.sim.settle(max_time=2.0)
                if seed == args.first_seed and shot < 2:
                    transcript.append(f"(object {pushed}: {behavior} -> {effect}, put back)")
        report(kept, stale, transcript, args.json)
        return 0
    finally:
        close_session(session, config.close_timeout)


if __name__ == "__main__":
    sys.exit(main())
