"""The console in a browser: frames a second on the page, and a typed question's time on the
page against the language service's own time. Over the bus, on a running stack.

    afford up && python benchmarks/bench_console.py [--objects 5] [--seconds 20]
                                                     [--questions 10] [--json FILE]

Needs a stack with learned models and its console (`afford up` on a data folder the main
job learned in). A reset table with ``--objects`` catalogue objects in a row; headless
chromium (Debian's, through Playwright) opens the console's page; the frames that reach
the page (decoded and drawn) are counted over ``--seconds``. Then ``--questions`` times,
for each object in turn, "what is object K?" is asked straight over the bus (the language's
own time, timed by this client) and typed into the page (Enter to the answer on the page,
timed by the page); the table does not change in between, so both get the same look.
Prints ``name value`` lines: frames/s on the page, the Kinect's own rate, the medians of
the two times and of their difference.
"""

from __future__ import annotations

import argparse
import datetime
import json
import shutil
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from playwright.sync_api import sync_playwright  # noqa: E402

from afford.experiment.novel import calibrated_worker  # noqa: E402
from afford.stack.launcher import LauncherConfig  # noqa: E402
from services.common.bus import close_session, open_session  # noqa: E402
from services.common.client import Client  # noqa: E402
from services.common.config import load_config  # noqa: E402

NAMES = ("box-cube", "ball-tennis", "cylinder-can", "cup-mug", "box-cube-small",
         "ball-large", "cylinder-pole")  # fmt: skip


def table(bus: Client, objects: int) -> list[int]:
    bus.sim.reset(seed=0)
    ys = [0.12 * (k - (objects - 1) / 2) for k in range(objects)]
    ids = [bus.sim.spawn(name=NAMES[k % len(NAMES)], x=-0.30, y=y).object.id
           for k, y in enumerate(ys)]  # fmt: skip
    bus.sim.settle(max_time=2.0)
    return ids


def frame_rate(page, seconds: float) -> tuple[float, int]:
    page.wait_for_function("window.afford.frames > 3", timeout=60e3)
    first = page.evaluate("[window.afford.frames, window.afford.lastFrame.seq, performance.now()]")
    time.sleep(seconds)
    last = page.evaluate("[window.afford.frames, window.afford.lastFrame.seq, performance.now()]")
    took = (last[2] - first[2]) / 1e3
    return (last[0] - first[0]) / took, last[1] - first[1]


def typed(page, text: str) -> dict:
    answers = page.evaluate("window.afford.answers")
    page.fill("#text", text)
    page.press("#text", "Enter")
    page.wait_for_function(f"window.afford.answers > {answers}", timeout=300e3)
    return page.evaluate("window.afford.lastAnswer")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--questions", type=int, default=10)
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args()
    config = load_config(LauncherConfig, "launcher")
    session = open_session(config.router, shm=False)
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        print("bench_console: chromium is needed (apt-get install chromium)", file=sys.stderr)
        return 2
    try:
        instance = calibrated_worker(session, config)
        bus = Client(session, config.robot, instance)
        language = Client(session, config.robot).language
        url = Client(session, config.robot).console.info().url
        ids = table(bus, args.objects)
        with sync_playwright() as engine:
            browser = engine.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            page.goto(url)
            ids_js = json.dumps(ids)
            page.wait_for_function(
                f"{ids_js}.every(n => window.afford.boxes.some(b => b.number === n))",
                timeout=60e3,
            )
            fps, kinect_frames = frame_rate(page, args.seconds)
            own, on_page, console = [], [], []
            for k in range(args.questions):
                text = f"what is object {ids[k % len(ids)]}?"
                started = time.perf_counter()
                direct = language.ask(text=text, timeout=120)
                own.append(1e3 * (time.perf_counter() - started))
                reply = typed(page, text)
                if reply["answer"] != direct.answer:
                    print(f"differs: {direct.answer!r} / {reply['answer']!r}", file=sys.stderr)
                on_page.append(reply["page_ms"])
                console.append(reply["took_ms"])
            browser.close()
    finally:
        close_session(session, 2.0)
    over = [p - o for p, o in zip(on_page, own, strict=True)]
    figures = {
        "measured": datetime.date.today().isoformat(),
        "command": " ".join(["python benchmarks/bench_console.py", *sys.argv[1:]]),
        "objects": args.objects,
        "page_frames_per_s": round(fps, 2),
        "kinect_frames_in_window": kinect_frames,
        "language_own_ms_median": round(statistics.median(own), 1),
        "console_round_trip_ms_median": round(statistics.median(console), 1),
        "page_ms_median": round(statistics.median(on_page), 1),
        "page_minus_language_ms_median": round(statistics.median(over), 1),
        "page_minus_language_ms_max": round(max(over), 1),
        "questions": args.questions,
    }
    for name, value in figures.items():
        print(f"{name} {value}")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
