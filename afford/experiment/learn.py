"""``afford learn`` and ``afford evaluate``: train and cross-validate the affordance
predictors (Table 4.1), learn the concepts, and print their figures."""

from __future__ import annotations

import sys

import zenoh

from afford.experiment import profile as profiling
from bus_schema.affordance import TOOLS_SUFFIX, is_tools_run, tools_run
from bus_schema.concept import AdverbLearned, AdverbsLearned, LearnReply, Skipped, WordFigure
from bus_schema.errors import RpcError
from services.common.bus import alive_instances
from services.common.client import Client


def cmd_learn(session: zenoh.Session, config, run: str = "", seeds: int = 3) -> int:
    """Train the affordance predictors on a run (default: the newest), print Table 4.1 for
    each of ``seeds`` fold seeds, then, when a concept service is up, learn the concepts
    with each seed (seed 0 last, so it is the model served) and print their figures; last,
    each stage's wall time and the stack's CPU in it."""
    if is_tools_run(run):
        print(
            f"afford learn: {run} is a tool run: `afford learn --run "
            f"{run.removesuffix(TOOLS_SUFFIX)}` learns it beside the run it goes with",
            file=sys.stderr,
        )
        return 2
    client = Client(session, config.robot, timeout=1800)
    affordance = client.affordance
    stages = profiling.Stages(session, config.robot)
    trained = stages.run("train the predictors", lambda: affordance.train(run=run))
    print(f"trained {trained.model} on run {trained.run} in {trained.seconds:.1f} s")
    table_4_1(affordance, trained.run, seeds, stages)
    reply = stages.run(
        "ablation: pose and size only",
        lambda: affordance.evaluate(folds=5, seed=0, run=trained.run, selection="geometry"),
    )
    print(
        "ablation, the box pose and size only (fold seed 0): "
        + " ".join(f"{b} {r.avg:.1f}" for b, r in reply.behaviors.items())
    )
    stages.run("the tool pushes", lambda: learn_tools(affordance, trained.run, seeds))
    alive = {service for service, _ in alive_instances(session, config.robot)}
    if "concept" not in alive:
        print("no concept service up: concepts not learned")
    else:
        for seed in reversed(range(seeds)):
            learned = stages.run(
                f"concepts, seed {seed}",
                lambda seed=seed: client.concept.learn(seed=seed, run=trained.run, timeout=3600),
            )
            print_concepts(seed, learned)
    print("where the learning's time went:")
    print("\n".join(f"  {line}" for line in stages.lines()))
    return 0


def table_4_1(affordance, run: str, seeds: int, stages) -> None:
    """Cross-validate the predictors on ``run`` (5 folds, stratified and grouped by object,
    each fold seed) and print Table 4.1; the affordance service keeps each evaluation for
    the report. The served predictor is not touched."""
    for seed in range(seeds):
        reply = stages.run(
            f"Table 4.1, fold seed {seed}",
            lambda seed=seed: affordance.evaluate(folds=5, seed=seed, run=run),
        )
        grouped = stages.run(
            f"Table 4.1 by object, fold seed {seed}",
            lambda seed=seed: affordance.evaluate(folds=5, seed=seed, run=run, by_object=True),
        )
        print(f"Table 4.1 of {run}, fold seed {seed} (by object: folds grouped by object)")
        header = f"{'behavior':<13} {'samples':>7} {'avg %':>6} {'max %':>6} {'min %':>6}"
        print(f"{header} {'by object %':>11}")
        for behavior, row in reply.behaviors.items():
            stats = f"{row.avg:>6.1f} {row.max:>6.1f} {row.min:>6.1f}"
            strict = grouped.behaviors.get(behavior)
            strict_text = f"{strict.avg:>11.1f}" if strict is not None else f"{'–':>11}"
            print(f"{behavior:<13} {row.samples:>7} {stats} {strict_text}")
        for behavior, why in reply.skipped.items():
            print(f"{behavior:<13} not evaluated: {why}")


def cmd_evaluate(session: zenoh.Session, config, run: str, seeds: int = 3) -> int:
    """``afford evaluate --run RUN``: Table 4.1 of a run (a uniform one, say) without
    training the served predictor on it."""
    client = Client(session, config.robot, timeout=1800)
    try:
        table_4_1(client.affordance, run, seeds, profiling.Stages(session, config.robot))
    except RpcError as exc:
        print(f"afford evaluate: {exc.message}", file=sys.stderr)
        return 1
    return 0


def print_concepts(seed: int, learned: LearnReply) -> None:
    """The figures of one seed's concept learning (a ``learn`` reply), a few lines."""
    soms = " ".join(f"{k} {v.accuracy:.1f}" for k, v in learned.soms.items())
    words = " ".join(
        f"{v.model}:{v.target} {v.avg:.0f}"
        for v in learned.words.values() if isinstance(v, WordFigure)
    )  # fmt: skip
    dist = " ".join(f"{k} {v:.1f}" for k, v in learned.distance_accuracy.items())
    print(f"concepts, seed {seed}: SOM % {soms}; SVL {learned.svl.avg:.1f}")
    print(f"  distances % {dist}")
    print(f"  words % {words}")
    chosen = " ".join(
        f"{target}:{c.model} (by object, chosen without the fold: {c.held_out:.1f})"
        for target, c in learned.naming.items()
    )
    print(f"  naming models {chosen or 'none chosen'}")
    relative = learned.relative
    if isinstance(relative, Skipped):
        said = relative.why
    else:
        said = " ".join(
            f"{pair}:{name} {r.avg:.0f}/{r.novel_pairs or 0:.0f}"
            for pair, models in relative.pairs.items()
            for name, r in models.items() if r.avg is not None
        )  # fmt: skip
    print(f"  relative adjectives % (pairs / novel pairs) {said}")
    print(f"  adverbs % (S / S-all / chance) {adverb_summary(learned.adverbs)}")


def learn_tools(affordance, run: str, seeds: int) -> None:
    """When the run has a tool run (``afford collect --tools``): train the tool pushes'
    predictor on it and print their accuracy per fold seed beside chance (the commonest
    effect's share): stratified (with the balanced accuracy), by object and by tool."""
    tools = tools_run(run)
    info = next((r for r in affordance.runs().runs if r.run == tools), None)
    if info is None or info.count == 0:
        return
    trained = affordance.train(run=tools)
    print(f"trained {trained.model} on the tool run {tools} in {trained.seconds:.1f} s")
    skipped: dict[str, str] = {}
    for seed in range(seeds):
        reply = affordance.evaluate(folds=5, seed=seed, run=tools)
        grouped = affordance.evaluate(folds=5, seed=seed, run=tools, by_object=True)
        by_tool = affordance.evaluate(folds=5, seed=seed, run=tools, by_tool=True)
        cells = []
        for behavior, row in reply.behaviors.items():
            held = [g.behaviors.get(behavior) for g in (grouped, by_tool)]
            a, b = (float("nan") if r is None else r.avg for r in held)
            cells.append(
                f"{behavior} {row.avg:.1f} (balanced {row.balanced:.1f}, by object {a:.1f}, "
                f"by tool {b:.1f})"
            )
        print(f"tool pushes %, fold seed {seed}: " + "; ".join(cells))
        skipped = reply.skipped
    for behavior, why in skipped.items():
        print(f"{behavior:<17} not evaluated: {why}")
    print("  chance (the commonest effect): " + chance_line(trained.labels))
    reply = affordance.evaluate(folds=5, seed=0, run=tools, selection="geometry")
    print(
        "  ablation, the object's box and the relations only (fold seed 0): "
        + " ".join(f"{b} {r.avg:.1f}" for b, r in reply.behaviors.items())
    )


def chance_line(labels: dict[str, dict[str, int]]) -> str:
    """Per behavior, the share (%) of its commonest effect: what always guessing it scores."""
    return " ".join(
        f"{b} {100 * max(c.values()) / sum(c.values()):.1f}" for b, c in labels.items() if c
    )


def adverb_summary(adverbs: AdverbsLearned | Skipped) -> str:
    """One line of a learn reply's adverb figures: per behavior and pair learned, the
    appearance model's, the baseline's and chance's accuracy (%); else why none."""
    if isinstance(adverbs, Skipped):
        return adverbs.why
    cells = " ".join(
        f"{behavior}:{pair} {r.models['S'].avg:.0f}/{r.models['S-all'].avg:.0f}/{r.chance:.0f}"
        for behavior, pairs in adverbs.behaviors.items()
        for pair, r in pairs.items() if isinstance(r, AdverbLearned)
    )  # fmt: skip
    return cells or "none learned"
