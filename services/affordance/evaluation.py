"""The affordance service's evaluations (thesis Table 4.1): the confusion matrix and label
counts an ``evaluate`` keeps, and the files it keeps them in, one per fold seed
(``models/evaluation[-tools|-uniform][-<selection>][-object]-<data hash>-seed<k>.json``),
which ``evaluations`` serves."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from bus_schema import affordance as msg
from bus_schema.affordance import is_tools_run, is_uniform_run
from bus_schema.sim import EFFECTS
from services.common.models import load_group, save_json


def confusion_matrix(truth: list[str], predicted: list[str]) -> list[list[int]]:
    """Counts, rows the true effect, columns the predicted one, both in EFFECTS order."""
    matrix = np.zeros((len(EFFECTS), len(EFFECTS)), dtype=int)
    for t, p in zip(truth, predicted, strict=True):
        matrix[EFFECTS.index(t), EFFECTS.index(p)] += 1
    return matrix.tolist()


def kind_of(run: str) -> str:
    """The ``EvaluationKind`` of a run, from its name."""
    return "tools" if is_tools_run(run) else "uniform" if is_uniform_run(run) else "hand"


def prefix_of(kind: str, selection: str, by_object: bool, by_tool: bool = False) -> str:
    """The stem an evaluation's files start with: ``evaluation[-tools|-uniform][-<selection
    other than relief>][-object|-tool]``, then ``-<data hash>-seed<k>.json``."""
    tag = "" if kind == "hand" else f"-{kind}"
    held_out = "-object" if by_object else "-tool" if by_tool else ""
    return f"evaluation{tag}{'' if selection == 'relief' else f'-{selection}'}{held_out}"


def balanced_accuracy(y, predicted) -> float:
    """The mean over the labels in ``y`` of each one's recall in ``predicted`` (%)."""
    y, predicted = np.asarray(y, dtype=str), np.asarray(predicted, dtype=str)
    return float(100 * np.mean([np.mean(predicted[y == label] == label) for label in set(y)]))


def label_counts(y: np.ndarray) -> dict[str, int]:
    labels, counts = np.unique(y, return_counts=True)
    return {str(k): int(v) for k, v in zip(labels, counts, strict=True)}


def keep(folder: Path, evaluation: msg.Evaluation) -> Path:
    """Write ``evaluation`` to its file in ``folder`` (whole or not at all)."""
    prefix = prefix_of(
        kind_of(evaluation.run), evaluation.selection, evaluation.by_object, evaluation.by_tool
    )
    path = folder / f"{prefix}-{evaluation.data_hash}-seed{evaluation.seed}.json"
    save_json(path, evaluation)
    return path


def newest(folder: Path, req: msg.Evaluations, log: logging.Logger) -> list[msg.Evaluation]:
    """The newest group of evaluations ``req`` asks for, in seed order (a file that cannot
    be read is skipped with a warning naming it)."""
    kind = kind_of(req.run) if req.run else req.kind
    prefix = prefix_of(kind, req.selection, req.by_object, req.by_tool)
    return load_group(folder, prefix, msg.Evaluation, log, run=req.run)
