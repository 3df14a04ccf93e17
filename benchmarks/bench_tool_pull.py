"""Pulls with a hook on uniform placements beyond the hand's reach: how many it brings within.

    python benchmarks/bench_tool_pull.py [--hook hook-long] [--engine pybullet] [--seed 0]
                                         [--limit N] [--json FILE]

The placements are ``sim.uniform``'s (seed ``--seed``, the 413 of the uniform run), those no
hand behavior's dry-run plan acts on (``reachable`` false). For each: a fresh world with the
object at its placement and the hook lying on the table's side away from it (``hook_spot``,
as the tool run lays it), one ``tool-pull`` (``sim.hook``: the hook is put into the hand, as
the tool run does), the tutor's label, and whether any of the six hand behaviors' dry-run
plans acts on the object where it came to rest (``sim.placements._pattern``, the test that
made it out of reach). A pull counts when the object ends on the table, upright (not
knocked), and within the hand's reach.
Each hook (``--hook``, repeat; default: every hook of the extras, longest first) is tried on
every placement; with two or more, also the robot's choice: the first hook whose own dry-run
plan reaches the object (the simulator's planner, as the hand's behaviors choose their hand).
Prints, per hook, the counts with a 95 % Wilson interval, the labels, the plan's refusals by
reason, the counts by noun, and the time per pull. In-process (no bus): the simulator's
physics only.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

from scipy.stats import binomtest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from afford.experiment.collector import hook_spot  # noqa: E402
from afford.report import inputs  # noqa: E402
from core.tool_relations import PULL  # noqa: E402
from sim.geometry import yaw_of  # noqa: E402
from sim.interaction import perform_with  # noqa: E402
from sim.objects import EXTRAS, load_catalogue  # noqa: E402
from sim.placements import _pattern  # noqa: E402
from sim.uniform import placements  # noqa: E402
from sim.world import World  # noqa: E402


def wilson(k: int, n: int) -> tuple[float, float]:
    """The 95 % Wilson interval of k successes in n tries (as shares; scipy's)."""
    if n == 0:
        return 0.0, 1.0
    ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
    return float(ci.low), float(ci.high)


def pull_once(world: World, spec, hook, p) -> dict:
    """One pull on placement ``p``: its label, whether a plan was made (and why not), and
    whether the object ends within the hand's reach, upright on the table."""
    world.reset(0)
    oid = world.spawn(spec, p.x, p.y, p.yaw)
    tool = world.spawn(hook, *hook_spot(p.y))
    world.settle(1.0)
    out = perform_with(world, oid, tool, PULL)
    pos, orn = out.after
    upright = out.label not in ("knocked", "disappeared")
    yaw = yaw_of(orn)
    within = upright and any(hand for hand, _ in _pattern(world, spec, pos[0], pos[1], yaw))
    return {
        "name": p.name, "index": p.index, "label": out.label, "planned": out.result.reached,
        "reason": out.result.reason, "moved": round(float(out.moved[0]), 4), "within": within,
    }  # fmt: skip


def report(name: str, rows: list[dict], catalogue) -> inputs.PullFigure:
    """Print one hook's (or the choice's) figures; returns them."""
    n, good = len(rows), sum(r["within"] for r in rows)
    planned = [r for r in rows if r["planned"]]
    kept = sum(r["within"] for r in planned)
    lo, hi = wilson(good, n)
    print(f"\n{name}: {good}/{n} brought within the hand's reach "
          f"({100 * good / max(1, n):.1f} %, 95 % {100 * lo:.0f}-{100 * hi:.0f}); "
          f"of the {len(planned)} its plan reached, {kept}")  # fmt: skip
    print("  labels:", dict(Counter(r["label"] for r in rows)))
    print(
        "  not planned:", dict(Counter(r["reason"].split(":")[0] for r in rows if not r["planned"]))
    )
    nouns = Counter()
    for r in rows:
        nouns[catalogue[r["name"]].noun, "n"] += 1
        nouns[catalogue[r["name"]].noun, "within"] += r["within"]
    kinds = sorted({k[0] for k in nouns})
    print("  by noun:", ", ".join(f"{k} {nouns[k, 'within']}/{nouns[k, 'n']}" for k in kinds))
    return inputs.PullFigure(tries=n, within=good, planned=len(planned), wilson=[lo, hi])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hook", action="append", help="an extras' hook (repeat; default: all)")
    parser.add_argument("--engine", default=None, help="pybullet (default) or mujoco")
    parser.add_argument("--seed", type=int, default=0, help="the uniform placements' seed")
    parser.add_argument("--limit", type=int, default=0, help="at most N placements (0: all)")
    parser.add_argument("--json", type=Path, help="write the figures and every pull here")
    args = parser.parse_args(argv)
    catalogue, extras = load_catalogue(), load_catalogue(EXTRAS)
    hooks = args.hook or sorted((n for n, s in extras.items() if s.shape == "hook"), key=lambda n:
                                -extras[n].size[0])  # fmt: skip
    bad = [h for h in hooks if h not in extras or extras[h].shape != "hook"]
    if bad:
        parser.error(f"--hook must be among {sorted(extras)}, got {bad}")
    started = time.monotonic()
    far = [p for p in placements(catalogue, args.seed) if not p.reachable]
    far = far[: args.limit] if args.limit else far
    print(f"{len(far)} uniform placements beyond the hand's reach (seed {args.seed}; "
          f"{time.monotonic() - started:.0f} s to find them)", flush=True)  # fmt: skip
    world = World(seed=0, engine=args.engine)
    rows, t0 = {h: [] for h in hooks}, time.monotonic()
    try:
        for hook in hooks:
            for k, p in enumerate(far, 1):
                rows[hook].append(pull_once(world, catalogue[p.name], extras[hook], p))
                if k % 20 == 0:
                    print(f"  {hook}: {k}/{len(far)} pulls", flush=True)
    finally:
        world.close()
    per_pull = (time.monotonic() - t0) / max(1, len(far) * len(hooks))
    engine = args.engine or "pybullet"
    figures = {h: report(f"{h} ({engine})", rows[h], catalogue) for h in hooks}
    if len(hooks) > 1:  # the robot's choice: the first hook (longest first) its own plan reaches
        chosen = [next((rows[h][k] for h in hooks if rows[h][k]["planned"]), rows[hooks[0]][k])
                  for k in range(len(far))]  # fmt: skip
        figures["either"] = report(f"the first of {hooks} whose plan reaches ({engine})",
                                   chosen, catalogue)  # fmt: skip
    print(f"\n{per_pull:.2f} s per pull (this machine)")
    if args.json:
        tries = {h: [inputs.PullTry(**r) for r in v] for h, v in rows.items()}
        doc = inputs.ToolPull(engine=engine, seed=args.seed, figures=figures, rows=tries)
        inputs.write(args.json, doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
