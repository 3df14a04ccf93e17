"""Saving a service's models whole, and loading the newest, robust to a bad file.

A model is a pickle beside a JSON record (``<stem>.json`` naming its ``file``). Both are
written to a ``.<pid>.tmp`` file, flushed to the disk and renamed over the old one
(``save``, ``save_json``), the pickle first: a process killed mid-write leaves at most a
temporary file, never a half-written model or record under its name, and a record names
only a pickle already whole. ``load_newest`` removes the temporary files of processes that
are gone. The newest record whose model loads and has the expected type wins; a corrupt,
truncated or foreign file is skipped with a warning that names it and says why, and the
reason is kept so the service's ``not_ready`` answer can say it too (instead of a
traceback at start-up).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import pickle
import re
from pathlib import Path
from typing import TypeVar

import msgspec
import psutil

T = TypeVar("T")


def _write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    tmp.replace(path)


def save(path: Path, model) -> None:
    """Pickle ``model`` to ``path`` whole or not at all."""
    _write(path, pickle.dumps(model, protocol=pickle.HIGHEST_PROTOCOL))


def save_json(path: Path, record) -> None:
    """Write ``record`` (a typed struct, or plain JSON data) as JSON to ``path`` whole or
    not at all."""
    _write(path, msgspec.json.format(msgspec.json.encode(record), indent=1))


def newest_group(folder: Path, prefix: str, run: str = "") -> list[Path]:
    """The files ``<prefix>-<hash>-seed<k>.json`` in ``folder`` of the hash written last
    (of a record of ``run``, when given): one result per seed of the newest data."""
    pattern = re.compile(rf"^{re.escape(prefix)}-[0-9a-f]{{16}}-seed\d+\.json$")
    files = [p for p in folder.glob(f"{prefix}-*-seed*.json") if pattern.match(p.name)]
    if run:
        files = [p for p in files if _run_of(p) == run]
    files.sort(key=lambda p: p.stat().st_mtime)
    if not files:
        return []
    newest = files[-1].name.rsplit("-seed", 1)[0]
    return sorted(p for p in files if p.name.rsplit("-seed", 1)[0] == newest)


def load_group(folder: Path, prefix: str, type_: type[T], log: logging.Logger, run: str = ""):
    """``newest_group``'s records decoded as ``type_`` (a Struct with a ``seed``), in seed
    order; a file that cannot be read or decoded is skipped with a warning naming it."""
    records: list[T] = []
    for path in newest_group(folder, prefix, run):
        try:
            records.append(msgspec.json.decode(path.read_bytes(), type=type_))
        except (OSError, msgspec.DecodeError, msgspec.ValidationError) as exc:
            log.warning("skipping the record %s: %s", path.name, exc)
    return sorted(records, key=lambda r: r.seed)


def _run_of(path: Path) -> str | None:
    """The ``run`` a JSON record names (None when it cannot be read)."""
    try:
        return json.loads(path.read_text()).get("run")
    except (OSError, ValueError, AttributeError):
        return None


def remove_partial(folder: Path, log: logging.Logger) -> int:
    """Remove the temporary files left by processes killed mid-write; the count removed."""
    removed = 0
    for tmp in folder.glob("*.tmp"):
        pid = tmp.suffixes[-2][1:] if len(tmp.suffixes) >= 2 else ""
        if pid.isdigit() and psutil.pid_exists(int(pid)) and int(pid) != os.getpid():
            continue  # a live process (another instance) is writing it
        try:
            tmp.unlink()
            removed += 1
            log.warning("removed %s, a model file left half-written by a stopped process", tmp)
        except FileNotFoundError:
            continue
    return removed


def _missing_fields(model) -> list[str]:
    """The dataclass fields a model unpickled from an older version lacks."""
    if not dataclasses.is_dataclass(model):
        return []
    return [f.name for f in dataclasses.fields(model) if f.name not in vars(model)]


def load_newest(folder: Path, pattern: str, kind: type, log: logging.Logger):
    """(model, record, problem): the newest loadable model of ``kind`` among the records
    matching ``pattern`` in ``folder`` (None, {} when none), and a sentence on the newest
    file that could not be loaded ("" when none failed)."""
    if folder.is_dir():
        remove_partial(folder, log)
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
            missing = _missing_fields(model)
            if missing:  # pickled by older code: learn again (the main job does)
                raise TypeError(f"made by an older version (no {', '.join(missing)}): learn again")
            return model, record, problem
        except Exception as exc:  # any unpickling failure: the file is skipped, not fatal
            why = f"{type(exc).__name__}: {exc}"
            log.warning("skipping the saved model %s: %s", name, why)
            problem = problem or f"the saved model {name} could not be loaded: {why}"
    return None, {}, problem


def why_not(problem: str) -> str:
    """The clause a ``not_ready`` answer adds when a saved model was skipped ("" if none)."""
    return f" ({problem})" if problem else ""
