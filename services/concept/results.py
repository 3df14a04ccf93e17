"""A learned model's figures as the concept port's typed structs (``bus_schema.concept``):
the ``learn`` reply, the record kept beside the model and served by ``results``, and the
figures the report draws (the SOM map, the prototypes' scatter, Table 4.3's distances, the
cost curves). The learner keeps plain dicts; they become typed here, at the port."""

from __future__ import annotations

from typing import TYPE_CHECKING

import msgspec
import numpy as np

from bus_schema import concept as msg
from bus_schema.sim import BEHAVIORS, EFFECTS
from services.concept.prototypes import TABLE_COLUMNS

if TYPE_CHECKING:
    from services.concept.learn import ConceptModel


def learn_reply(model: ConceptModel, file: str, run: str) -> msg.LearnReply:
    """The ``learn`` reply of ``model`` (saved as ``file``, learned from ``run``)."""
    return msg.LearnReply(
        model=file,
        run=run,
        counts=msgspec.convert(model.counts, msg.Counts),
        soms=soms(model),
        svl=msgspec.convert(model.svl, msg.FoldFigure),
        best_som=model.best_som,
        distance_accuracy=model.distance_accuracy,
        words=model.word_accuracy,
        seconds=model.seconds,
        relative=model.relative_accuracy,
        adverbs=model.adverb_accuracy,
        naming=msgspec.convert(model.naming, dict[str, msg.NamingChoice]),
    )


def soms(model: ConceptModel) -> dict[str, msg.SomFigure]:
    return msgspec.convert(model.soms, dict[str, msg.SomFigure])


def prototype_tables(model: ConceptModel) -> msg.PrototypeTables:
    """The prototype strings of the thesis's tables (4.2, 4.5, 4.8)."""
    ep = model.effect_prototypes
    a48, a8 = {}, {}
    for source, protos in model.adjective_prototypes.items():
        for adjective in protos.categories:
            row = protos.string(adjective)["all"]
            if source == "A48":  # 6 behaviors x 8 effects, as Table 4.5
                a48[adjective] = {b: row[8 * i : 8 * i + 8] for i, b in enumerate(BEHAVIORS)}
            else:
                a8[adjective] = row
    nouns = model.noun_prototypes
    return msg.PrototypeTables(
        effects={c: ep.string(c, TABLE_COLUMNS) for c in ep.categories},
        clusters=msg.Clusters(
            k=ep.clusters.k,
            mdl={int(k): float(v) for k, v in ep.clusters.mdl.items()},
            centres=ep.clusters.centres.tolist(),
            symbols=list(ep.cluster_symbols),
        ),
        nouns={c: nouns.string(c, TABLE_COLUMNS) for c in nouns.categories},
        adjectives_a48=a48,
        adjectives_a8=a8,
    )


def figures(model: ConceptModel) -> msg.ConceptFigures:
    """What the report draws from the model itself; the cost curves are measured now (a
    few seconds: the timings are this host's)."""
    from services.concept.costs import measure

    m, p = model.som_map, model.effect_prototypes
    som = msg.SomMap(
        rows=m.rows,
        cols=m.cols,
        labels=[EFFECTS[int(m.weights[i, -1])] for i in range(m.n_labels)],
        won=[int(sum(m.counts[i].get(m.n_features, {}).values())) for i in range(m.n_labels)],
    )
    scatter = msg.PrototypeScatter(
        means=p.means.ravel().tolist(),
        variances=p.variances.ravel().tolist(),
        symbols=[str(s) for s in p.symbols.ravel()],
        centres=p.clusters.centres.tolist(),
    )
    n = p.means.shape[1]
    costs = measure(p.means, p.variances, p.symbols != "*", features=(n // 4, n // 2, n))
    return msg.ConceptFigures(
        best_som=model.best_som,
        som=som,
        prototypes=scatter,
        categories=list(p.categories),
        instances=instance_distances(model),
        costs=msgspec.convert(costs, list[msg.CostRow]),
    )


def instance_distances(model: ConceptModel) -> list[msg.InstanceDistances]:
    """Table 4.3's layout: for one instance of each effect category (its member nearest
    the category mean), the distance to every category under d_mm, d_pm and d_e (the
    instance itself left out of the exemplars)."""
    from core import distances

    p = model.effect_prototypes
    mask = p.symbols != "*"
    rows = []
    for c in p.categories:
        members = model.members[c]
        k = int(np.argmin(np.linalg.norm(members - p.means[p.categories.index(c)], axis=1)))
        others = [model.members[o] if o != c else np.delete(members, k, axis=0)
                  for o in p.categories]  # fmt: skip
        if any(len(m) == 0 for m in others):
            continue  # a category of one member: no exemplar left for d_e
        for kind in distances.DISTANCES:
            d = distances.distances(members[k], kind, p.means, p.variances, mask, others)
            rows.append(msg.InstanceDistances(category=c, distance=kind, distances=d.tolist()))
    return rows
