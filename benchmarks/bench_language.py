"""How long the language service takes to answer, on a fresh and on an unchanged scene.

    afford up && python benchmarks/bench_language.py [--repeats 10]

Needs a stack with learned models (`afford collect`, `afford learn`). Three catalogue
objects are put on the table; each question is asked once on a changed scene (object 1
moved a few mm: perception looks at the table, a snapshot) and then ``repeats`` times on
the unchanged scene (the service reuses its last look). Prints the seconds of each as
``name value unit`` lines (the median of the repeats, and their maximum).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.experiment.novel import calibrated_worker  # noqa: E402
from afford.stack.launcher import LauncherConfig  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from services.common.config import load_config  # noqa: E402

SCENE = (("box-cube", -0.30, -0.15), ("ball-tennis", -0.30, 0.0), ("cylinder-can", -0.30, 0.15))
QUESTIONS = (
    "what is object 1?",
    "which objects are round?",
    "what happens if i push object 3 left?",
)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    config = load_config(LauncherConfig, "launcher")
    session = open_session(config.router)
    try:
        instance = calibrated_worker(session, config)
        bus = Client(session, config.robot)
        sim, language = bus.of(instance).sim, bus.language
        sim.reset(seed=0)
        for name, x, y in SCENE:
            sim.spawn(name=name, x=x, y=y)
        sim.settle(max_time=2.0)
        for k, question in enumerate(QUESTIONS):
            # a new scene for the first ask: object 1 moved by a few mm (the service keys its
            # last look on the objects' poses)
            sim.place(object=1, x=-0.30 + 0.003 * (k + 1), y=SCENE[0][2])
            sim.settle(max_time=2.0)
            started = time.perf_counter()
            first = language.ask(text=question, timeout=120)
            fresh = time.perf_counter() - started
            times = []
            for _ in range(args.repeats):
                started = time.perf_counter()
                again = language.ask(text=question, timeout=120)
                times.append(time.perf_counter() - started)
                if again.answer != first.answer:
                    print(f"answer changed on an unchanged scene: {question!r}", file=sys.stderr)
                    return 1
            tag = "_".join(question.strip("?").split()[:2] + question.strip("?").split()[-1:])
            print(f"ask_{tag}_fresh_scene {fresh:.3f} s ({first.status}: {first.answer!r})")
            print(f"ask_{tag}_unchanged_median {statistics.median(times):.3f} s")
            print(f"ask_{tag}_unchanged_max {max(times):.3f} s")
    finally:
        close_session(session, config.close_timeout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
