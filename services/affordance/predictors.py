"""The affordance predictors' seven ops (train, evaluate, evaluations, predict,
predict_many, predict_tools, info): per behavior a ReliefF + SVM effect predictor trained
on a stored run, Table 4.1's cross-validation, A48 and A8, and the tool pushes' predictor.

Models are versioned files in ``<data_dir>/models/``: ``affordance-<data hash>.pkl`` (the
fitted predictors) beside a ``.json`` with the run, the data hash, the parameters, the
selected features and the training time; the newest one is loaded at start.
"""

from __future__ import annotations

import hashlib
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np

from bus_schema import affordance as msg
from bus_schema.errors import BadRequest, NotReady
from bus_schema.sim import BEHAVIORS, EFFECTS, TOOL_BEHAVIORS
from core import parallel, tool_relations
from services.affordance import evaluation
from services.affordance.evaluation import confusion_matrix, label_counts
from services.affordance.storage import StoreOps
from services.common.models import load_newest, save, save_json, why_not
from services.common.node import Node


def _learners():
    """The predictors' module, imported when first needed: with scikit-learn it adds ~150
    MB to the process, which the store's work during a collection does not need."""
    from services.affordance import model

    return model


def training_data(items) -> tuple[dict[str, tuple], str]:
    """Per behavior (features, labels, object names, tool names: "" for the hand's) of the
    interactions, and a hash of what the learners see. A learner sees what perception saw
    and the tutor's label, and nothing else: the features are each interaction's ``before``
    vector (the perception layout); no ground-truth field (``truth``: poses, noun,
    adjectives, reach) reaches it; the tool's name only groups folds.
    Interactions whose object perception never saw are left out. A tool push's row is the
    object's and the tool's vectors with their relations (``core.tool_relations``: from the
    two perceived boxes and the robot's body schema). The behaviors come in ``BEHAVIORS``
    order (then the tool pushes'): the order of A48's blocks."""
    by_behavior: dict[str, tuple[list, list, list, list]] = {}
    digest = hashlib.sha256()
    for item in items:
        if item.truth.unseen:  # perception never saw the object: no features
            continue
        mine = by_behavior.setdefault(item.behavior, ([], [], [], []))
        values = (item.before, item.label, item.object, item.truth.tool)
        for column, value in zip(mine, values, strict=True):
            column.append(value)  # the names only group the folds: no learner sees them
        digest.update(item.before.tobytes() + item.label.encode())
    order = [b for b in BEHAVIORS + TOOL_BEHAVIORS if b in by_behavior]  # A48's block order
    data = {b: tuple(np.array(v) for v in by_behavior[b]) for b in order}
    for b in set(order) & set(TOOL_BEHAVIORS):
        data[b] = (tool_relations.rows(data[b][0], b), *data[b][1:])
        digest.update(tool_relations.fingerprint().encode())  # the relations are seen too
    return data, digest.hexdigest()[:16]


class Predictors:
    """The predictors' handlers, trained on the runs ``store`` reads."""

    def __init__(self, node: Node, store: StoreOps):
        self.node = node
        self.store = store
        self.models_dir = Path(node.config.data_dir) / "models"
        self.lock = threading.Lock()
        self.models: dict | None = None
        self.meta: dict = {}
        self.tool_models: dict | None = None  # the tool pushes' (a tool run's ``train``)
        self.tool_meta: dict = {}
        self._load_newest()

    def handlers(self) -> dict:
        return {
            msg.Train: self.handle_train,
            msg.Evaluate: self.handle_evaluate,
            msg.Evaluations: self.handle_evaluations,
            msg.Predict: self.handle_predict,
            msg.PredictMany: self.handle_predict_many,
            msg.PredictTools: self.handle_predict_tools,
            msg.Info: self.handle_info,
        }

    def _load_newest(self) -> None:
        models, meta, self.load_problem = load_newest(
            self.models_dir, "affordance-*.json", dict, self.node.log
        )
        if models is not None:
            self.models, self.meta = models, meta
        tools, meta, self.tool_problem = load_newest(
            self.models_dir, "tools-*.json", dict, self.node.log
        )
        if tools is not None:
            self.tool_models, self.tool_meta = tools, meta

    def _data(self, run: str):
        run, items = self.store.interactions_of(run)
        if not items:
            raise NotReady(
                f"run {run!r} has no interactions yet: `afford collect --run {run}` records them"
            )
        data, digest = training_data(items)
        return run, data, digest

    def handle_train(self, req: msg.Train) -> msg.TrainReply:
        started = time.perf_counter()
        run, data, data_hash = self._data(req.run)
        fit = parallel.delayed(_learners().fit_behavior)  # the behaviors side by side
        fitted = parallel.run([fit(x, y, req.seed, req.selection) for x, y, *_ in data.values()])
        models = dict(zip(data, fitted, strict=True))
        tools = set(data) <= set(TOOL_BEHAVIORS)
        kind = "tools" if tools else "affordance"
        meta = {
            "file": f"{kind}-{data_hash}.pkl",
            "run": run,
            "data_hash": data_hash,
            "seed": req.seed,
            "selection": req.selection,
            "trained_at": time.time(),
            "features": int(next(iter(data.values()))[0].shape[1]),
            "behaviors": {
                b: {
                    "samples": len(data[b][1]),
                    "labels": dict(Counter(str(v) for v in data[b][1]).most_common()),
                    "selected": m.selected.tolist(),
                    "params": m.params,
                    "constant": m.constant,
                }
                for b, m in models.items()
            },
        }
        save(self.models_dir / meta["file"], models)  # the pickle whole, then its record
        save_json(self.models_dir / f"{kind}-{data_hash}.json", meta)
        with self.lock:
            if tools:
                self.tool_models, self.tool_meta = models, meta
            else:
                self.models, self.meta = models, meta
        return msg.TrainReply(
            model=meta["file"],
            run=run,
            data_hash=data_hash,
            samples={b: len(data[b][1]) for b in data},
            selected={b: len(m.selected) for b, m in models.items()},
            seconds=time.perf_counter() - started,
            labels={b: v["labels"] for b, v in meta["behaviors"].items()},
        )

    def handle_evaluate(self, req: msg.Evaluate) -> msg.EvaluateReply:
        started = time.perf_counter()
        run, data, data_hash = self._data(req.run)
        if req.by_tool and (req.by_object or not set(data) <= set(TOOL_BEHAVIORS)):
            why = "not with by_object" if req.by_object else f"run {run!r} holds no tool"
            raise BadRequest(f"`by_tool` groups a tool run's folds by its tools: {why}", "by_tool")
        out, skipped, confusion = {}, {}, {}
        learners = _learners()
        folded, jobs = {}, []  # every behavior's outer folds, run in one pool
        for behavior, (x, y, objects, tools) in data.items():
            _, counts = np.unique(y, return_counts=True)
            if counts.max() < 2:
                skipped[behavior] = f"{len(y)} interactions, no effect seen twice: nothing to fold"
            elif len(counts) >= 2:
                groups = objects if req.by_object else tools if req.by_tool else None
                if groups is not None and len(set(groups)) < 2:
                    skipped[behavior] = (
                        f"one {'object' if req.by_object else 'tool'} only: nothing to hold out"
                    )
                    continue
                splits, mine = learners.outer_folds(
                    x, y, req.folds, req.seed, req.selection, groups=groups
                )
                folded[behavior] = (splits, len(jobs), len(jobs) + len(mine))
                jobs += mine
        results = parallel.run(jobs)
        for behavior, (_, y, *_) in data.items():
            if behavior in skipped:
                continue
            if behavior in folded:
                splits, first, last = folded[behavior]
                scores, predicted = learners.fold_scores(y, splits, results[first:last])
            else:  # one effect only: every prediction is right
                scores, predicted = [1.0], [str(v) for v in y]
            pct = [100.0 * s for s in scores]
            out[behavior] = msg.FoldStats(
                avg=float(np.mean(pct)), max=max(pct), min=min(pct), folds=pct, samples=len(y),
                balanced=evaluation.balanced_accuracy(y, predicted),
            )  # fmt: skip
            confusion[behavior] = confusion_matrix(list(y), predicted)
        record = msg.Evaluation(
            run=run,
            data_hash=data_hash,
            folds=req.folds,
            seed=req.seed,
            selection=req.selection,
            by_object=req.by_object,
            by_tool=req.by_tool,
            labels={b: label_counts(y) for b, (_, y, *_) in data.items()},
            seconds=time.perf_counter() - started,
            behaviors=out,
            skipped=skipped,
            confusion=confusion,
        )
        evaluation.keep(self.models_dir, record)  # `evaluations` serves it
        return msg.EvaluateReply(run=run, behaviors=out, skipped=skipped)

    def handle_evaluations(self, req: msg.Evaluations) -> msg.EvaluationsReply:
        return msg.EvaluationsReply(
            evaluations=evaluation.newest(self.models_dir, req, self.node.log)
        )

    def _predictors(self) -> dict:
        with self.lock:
            models = self.models
        if models is None:
            why = why_not(self.load_problem)
            raise NotReady(f"no trained model yet: the `train` op (`afford learn`) makes one{why}")
        return models

    def _rows(self, rows: list[list[float]], field: str, size: int = 0) -> np.ndarray:
        """``rows`` as an array, each of ``size`` values (default: the model's perception
        layout); a row of another length or holding a NaN is refused naming ``field``."""
        size = size or self.meta["features"]
        for k, row in enumerate(rows):
            if len(row) != size:
                where = f"{field}[{k}]" if len(rows) > 1 else field
                raise BadRequest(
                    f"`{where}` must have {size} values (the perception layout), got {len(row)}",
                    field,
                )
        x = np.array(rows, dtype=float).reshape(len(rows), size)
        if not np.isfinite(x).all():
            k = int(np.flatnonzero(~np.isfinite(x).all(axis=1))[0])
            raise BadRequest(f"`{field}` row {k} holds a NaN or infinity", field)
        return x

    def handle_predict(self, req: msg.Predict) -> msg.PredictReply:
        models = self._predictors()
        features = self._rows([req.features], "features")[0]
        a48, a8 = _learners().affordance_vectors(models, features)
        per = {b: m.probabilities(features)[0].tolist() for b, m in models.items()}
        return msg.PredictReply(
            effects=list(EFFECTS), behaviors=per, a48=a48.tolist(), a8=a8.tolist()
        )

    def handle_predict_many(self, req: msg.PredictMany) -> msg.PredictManyReply:
        models = self._predictors()
        if not req.features:
            return msg.PredictManyReply(a48=[], a8=[])
        a48, a8 = _learners().affordance_vectors(models, self._rows(req.features, "features"))
        return msg.PredictManyReply(a48=a48.tolist(), a8=a8.tolist())

    def handle_predict_tools(self, req: msg.PredictTools) -> msg.PredictToolsReply:
        with self.lock:
            models, meta = self.tool_models, self.tool_meta
        if models is None:
            why = why_not(self.tool_problem)
            raise NotReady(
                "no tool predictor yet: `train` on a tool run (`afford collect --tools`, then "
                f"`afford learn`) makes one{why}"
            )
        if meta["features"] != tool_relations.WIDTH:
            raise NotReady(
                f"the tool predictor {meta['file']} was trained on rows of {meta['features']} "
                f"values, not today's {tool_relations.WIDTH} (object, tool, relations): "
                "`train` on the tool run again"
            )
        features = self._rows([req.features], "features", tool_relations.SIZE)[0]
        tool = self._rows([req.tool], "tool", tool_relations.SIZE)[0]
        per = {  # what the tool looks fit for (a stick pushes, a hook pulls); else all
            b: m.probabilities(tool_relations.row(features, tool, b))[0].tolist()
            for b, m in models.items()
            if tool_relations.can_do(tool, b) is not False
        }
        return msg.PredictToolsReply(model=meta["file"], effects=list(EFFECTS), behaviors=per)

    def handle_info(self, req: msg.Info) -> msg.InfoReply:
        with self.lock:
            meta = self.tool_meta if req.tools else self.meta
        if not meta:
            why = why_not(self.tool_problem if req.tools else self.load_problem)
            raise NotReady(f"no trained {'tool ' if req.tools else ''}model yet{why}")
        return msg.InfoReply(
            model=meta["file"],
            run=meta["run"],
            data_hash=meta["data_hash"],
            behaviors={
                b: msg.BehaviorInfo(
                    samples=v["samples"],
                    labels=v["labels"],
                    selected=v["selected"],
                    params=v["params"],
                    constant=v["constant"] or "",
                )
                for b, v in meta["behaviors"].items()
            },
        )
