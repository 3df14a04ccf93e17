"""Loading a service's newest saved model, robust to a bad file.

A model is a pickle beside a JSON record (``<stem>.json`` naming its ``file``). The newest
record whose model loads and has the expected type wins; a corrupt, truncated or foreign
file is skipped with a warning that names it and says why, and the reason is kept so the
service's ``not_ready`` answer can say it too (instead of a traceback at start-up).
"""

from __future__ import annotations

import json
import logging
import pickle
from pathlib import Path


def load_newest(folder: Path, pattern: str, kind: type, log: logging.Logger):
    """(model, record, problem): the newest loadable model of ``kind`` among the records
    matching ``pattern`` in ``folder`` (None, {} when none), and a sentence on the newest
    file that could not be loaded ("" when none failed)."""
    records = sorted(folder.glob(pattern), key=lambda p: p.stat().st_mtime, reverse=True)
    problem = ""
    for path in records:
        name = path.name
        try:
            record = json.loads(path.read_text())
            name = f"{path.name} ({record['file']})"
            with open(folder / record["file"], "rb") as handle:
                model = pickle.load(handle)
            if not isinstance(model, kind):
                raise TypeError(f"holds a {type(model).__name__}, not a {kind.__name__}")
            return model, record, problem
        except Exception as exc:  # any unpickling failure: the file is skipped, not fatal
            why = f"{type(exc).__name__}: {exc}"
            log.warning("skipping the saved model %s: %s", name, why)
            problem = problem or f"the saved model {name} could not be loaded: {why}"
    return None, {}, problem


def why_not(problem: str) -> str:
    """The clause a ``not_ready`` answer adds when a saved model was skipped ("" if none)."""
    return f" ({problem})" if problem else ""
