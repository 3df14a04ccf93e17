"""Concept ports -> the learner (services.concept.learn) and its saved model.

``learn`` fetches a run's interactions from the affordance service (the experience store's
owner, over the bus) and asks it for every noun instance's A48 and A8 vectors; the model goes to
``<data_dir>/models/concept-<run hash>-seed<k>.pkl`` beside a ``.json`` record of every
figure (``ConceptRecord``), which ``results`` serves with the figures drawn from the model
(the report's, over the bus). The newest model is loaded at start.
"""

from __future__ import annotations

import hashlib
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bus_schema import concept as msg
from bus_schema.errors import BadRequest, NotFound, NotReady, RequestError, RpcError
from core import parallel
from core.vocabulary import PAIR_OF as ADJECTIVES
from services.common.bus import live_instances
from services.common.client import Client, relay
from services.common.experience import iter_run
from services.common.models import load_group, load_newest, save, save_json, why_not
from services.common.node import Node
from services.concept import results
from services.concept.prototypes import TABLE_COLUMNS

if TYPE_CHECKING:
    from services.concept import learn as learner


def _learner():
    """The learning module, imported when first needed: with scikit-learn (and the pandas
    and scipy.stats it brings) it adds ~150 MB to the process, which a stack that has
    learned nothing yet, or is collecting, does not need."""
    from services.concept import learn

    return learn


#: the most views one classify fuses (a track's recent snapshots)
MAX_VIEWS = 50


class Concept:
    def __init__(self, node: Node):
        self.node = node
        data = Path(node.config.data_dir)
        self.models_dir = data / "models"
        self.affordance = Client(node.session, node.config.robot).affordance
        self.lock = threading.Lock()
        self.model: learner.ConceptModel | None = None
        self.meta: dict = {}
        self._load_newest()
        node.rpc(
            msg.CONCEPT_RPC,
            {
                msg.Learn: self.handle_learn,
                msg.Categories: self.handle_categories,
                msg.Prototype: self.handle_prototype,
                msg.Classify: self.handle_classify,
                msg.Categorise: self.handle_categorise,
                msg.Compare: self.handle_compare,
                msg.Adverbs: self.handle_adverbs,
                msg.Results: self.handle_results,
            },
        )

    def _load_newest(self) -> None:
        self.load_problem = ""
        if not any(self.models_dir.glob("concept-*.json")):
            return  # nothing saved: the learner is not loaded yet
        model, meta, self.load_problem = load_newest(
            self.models_dir, "concept-*.json", _learner().ConceptModel, self.node.log
        )
        if model is not None:
            self.model, self.meta = model, meta

    def _current(self) -> learner.ConceptModel:
        with self.lock:
            model = self.model
        if model is None:
            why = why_not(self.load_problem)
            raise NotReady(
                f"no concepts learned yet: the `learn` op (`afford learn`) makes them{why}"
            )
        return model

    def _affordances(self, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A48 and A8 of one object."""
        a48, a8 = self._affordances_of_many(np.atleast_2d(features))
        return a48[0], a8[0]

    def _affordances_of_many(self, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A48 and A8 of every row of ``features``, in one request."""
        try:
            rows = np.asarray(features, dtype=float).tolist()
            reply = self.affordance.predict_many(features=rows, timeout=120)
        except RpcError as exc:
            raise relay(exc, f"{exc} (train the affordance predictors first)") from None
        return np.array(reply.a48), np.array(reply.a8)

    def _word_affordances(self, model, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A48 and A8 of the object put at the words' place (``learn.word_view``), as the
        words were learned from."""
        a48, a8 = self._word_affordances_of_many(model, [features])
        return a48[0], a8[0]

    def _word_affordances_of_many(self, model, rows) -> tuple[np.ndarray, np.ndarray]:
        """``_word_affordances`` of several feature vectors, in one request."""
        pose = model.word_pose
        views = [_learner().word_view(f, model.names, pose) for f in rows]
        return self._affordances_of_many(np.array(views))

    def _catalogue(self) -> dict | None:
        """The objects' true shape and size from a live simulator (the relative
        adjectives' tutor, as the simulator is every label's); None when none answers."""
        robot = self.node.config.robot
        live = live_instances(self.node.session, "simulator", robot)
        if not live:
            return None
        sim = Client(self.node.session, robot).of(live[0]).sim
        try:
            entries = sim.catalogue(timeout=30).objects
        except RpcError as exc:
            self.node.log.warning("no catalogue for the relative adjectives: %s", exc)
            return None
        return {e.name: (e.shape, tuple(e.extents)) for e in entries}

    def _features(self, values: list[float], field: str) -> np.ndarray:
        model = self._current()
        if len(values) != len(model.names):
            raise BadRequest(
                f"`{field}` must have {len(model.names)} values (the perception layout), "
                f"got {len(values)}",
                field,
            )
        return np.array(values, dtype=float)

    # --- handlers -----------------------------------------------------------------------

    def handle_learn(self, req: msg.Learn) -> msg.LearnReply:
        try:
            run, names, fetched = iter_run(self.affordance, req.run, samples=True)
            items = list(fetched)
        except RpcError as exc:  # no store or run there, or no affordance service up
            field = "run" if exc.code == "not_found" else ""
            why = f"the experience store is the affordance service's: {exc}"
            raise relay(exc, why, field) from None
        digest = hashlib.sha256(run.encode())
        for item in items:
            digest.update(item.before.tobytes() + item.after.tobytes() + item.label.encode())
        try:
            model = _learner().learn(
                items,
                names,
                self._affordances_of_many,
                seed=req.seed,
                trials=req.trials,
                epochs=req.epochs,
                progress=lambda stage: self.node.log.info("learn: %s", stage),
                catalogue=self._catalogue(),
            )
        except ValueError as exc:
            raise NotReady(str(exc)) from None
        except parallel.WorkerLost as exc:  # killed, or out of memory: the model kept is the last
            raise RequestError(
                f"learning was cut off: {exc}; the model served is still the last one learned "
                "(send `learn` again)",
                code="aborted",
            ) from None
        data_hash = digest.hexdigest()[:16]
        stem = f"concept-{data_hash}-seed{req.seed}"
        reply = results.learn_reply(model, f"{stem}.pkl", run)
        record = msg.ConceptRecord(
            file=reply.model, run=run, data_hash=data_hash, seed=req.seed, trials=req.trials,
            epochs=req.epochs, learned_at=time.time(), learned=reply,
            prototypes=results.prototype_tables(model),
        )  # fmt: skip
        save(self.models_dir / record.file, model)  # the pickle whole, then its record
        save_json(self.models_dir / f"{stem}.json", record)
        with self.lock:
            self.model, self.meta = model, {"file": record.file}
        return reply

    def handle_results(self, req: msg.Results) -> msg.ResultsReply:
        records = load_group(self.models_dir, "concept", msg.ConceptRecord, self.node.log, req.run)
        if not req.figures or not records:
            return msg.ResultsReply(records=records)
        model, problem = self._model_of(records[0].file)
        figures = results.figures(model) if model is not None else None
        return msg.ResultsReply(records=records, figures=figures, problem=problem)

    def _model_of(self, file: str):
        """The model saved as ``file`` (the one served when it is that), and why not."""
        with self.lock:
            if self.model is not None and self.meta.get("file") == file:
                return self.model, ""
        model, _, problem = load_newest(
            self.models_dir, file.replace(".pkl", ".json"), _learner().ConceptModel,
            self.node.log,
        )  # fmt: skip
        return model, problem or ("" if model is not None else f"no model {file}")

    def handle_categories(self, _: msg.Categories) -> msg.CategoriesReply:
        model = self._current()
        p = model.effect_prototypes
        return msg.CategoriesReply(
            model=self.meta.get("file", ""),
            best_som=model.best_som,
            categories=[
                msg.Category(
                    name=c, size=len(model.members[c]), prototype=p.string(c, TABLE_COLUMNS)
                )
                for c in p.categories
            ],
            soms=results.soms(model),
        )

    def handle_prototype(self, req: msg.Prototype) -> msg.PrototypeReply:
        model = self._current()
        if req.kind == "effect":
            protos, columns = model.effect_prototypes, TABLE_COLUMNS
        elif req.kind == "noun":
            protos, columns = model.noun_prototypes, TABLE_COLUMNS
        else:
            if req.source not in model.adjective_prototypes:
                raise NotFound(f"no {req.source} adjective prototypes in the model", "source")
            protos, columns = model.adjective_prototypes[req.source], None
            if req.name not in ADJECTIVES:
                raise NotFound(
                    f"unknown adjective {req.name!r}; known: {sorted(ADJECTIVES)}", field="name"
                )
        if req.name not in protos.categories:
            raise NotFound(
                f"no {req.kind} {req.name!r} in the model; known: {protos.categories}",
                field="name",
            )
        k = protos.categories.index(req.name)
        members = []
        if req.members and req.kind == "effect":
            members = model.members[req.name].tolist()
        span = model.scale.span.tolist() if req.kind != "adjective" else [1.0] * len(protos.names)
        return msg.PrototypeReply(
            kind=req.kind,
            name=req.name,
            columns=protos.string(req.name, columns) if columns else {},
            string=protos.string(req.name)["all"],
            features=protos.names,
            means=protos.means[k].tolist(),
            variances=protos.variances[k].tolist(),
            span=span,
            members=members,
        )

    def handle_classify(self, req: msg.Classify) -> msg.ClassifyReply:
        model = self._current()
        if bool(req.features) == bool(req.views):
            raise BadRequest(
                "give `features` (one view) or `views` (several), not both and not neither",
                "features" if req.features else "views",
            )
        if req.views:
            if len(req.views) > MAX_VIEWS:
                raise BadRequest(f"at most {MAX_VIEWS} views, got {len(req.views)}", "views")
            rows = [self._features(v, f"views[{k}]") for k, v in enumerate(req.views)]
        else:
            rows = [self._features(req.features, "features")]
        features = np.array(rows)
        a48, a8 = self._word_affordances_of_many(model, features)
        targets = _learner().classify(model, features, a48, a8)
        return msg.ClassifyReply(
            targets={
                t: {name: msg.WordGuess(**guess) for name, guess in by_model.items()}
                for t, by_model in targets.items()
            },
            a8=a8.mean(axis=0).tolist(),
            naming={t: c["model"] for t, c in model.naming.items()},
            views=len(rows),
        )

    def handle_categorise(self, req: msg.Categorise) -> msg.CategoriseReply:
        model = self._current()
        effect = self._features(req.effect, "effect")
        category, dist = model.categorise(effect, req.distance)
        return msg.CategoriseReply(category=category, distance=req.distance, distances=dist)

    def handle_compare(self, req: msg.Compare) -> msg.CompareReply:
        model = self._current()
        a, b = self._features(req.a, "a"), self._features(req.b, "b")
        found = _learner().compare(
            model,
            (a, self._word_affordances(model, a)[0]),
            (b, self._word_affordances(model, b)[0]),
            req.adjective,
        )
        if not found:
            why = getattr(model.relative_accuracy, "why", "not learned")
            raise NotReady(
                f"no relative adjectives in this model ({why}): `afford learn` with a "
                "simulator up learns them"
            )
        return msg.CompareReply(adjective=req.adjective, probability=found)

    def handle_adverbs(self, req: msg.Adverbs) -> msg.AdverbsReply:
        model = self._current()
        features = self._features(req.features, "features")
        from services.concept import adverbs  # with the learner: see _learner

        found = adverbs.how_it_moves(
            model.adverb_models, req.behavior, features,
            self._affordances(features)[0], model.scale,
        )  # fmt: skip
        if found is None:
            why = getattr(model.adverb_accuracy, "why", "not learned")
            raise NotReady(
                f"no adverbs in this model ({why}): `afford learn` with a simulator up learns them"
            )
        return msg.AdverbsReply(
            behavior=req.behavior,
            words={
                pair: {
                    source: msg.AdverbGuess(label=g["label"], confidence=g["confidence"])
                    for source, g in by_source.items()
                }
                for pair, by_source in found.items()
            },
        )
