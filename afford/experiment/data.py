"""A run of the experiment as a pandas DataFrame, for notebooks.

``load_run(source, run)`` takes a router endpoint (``"tcp/127.0.0.1:7447"``: the run is
fetched from the affordance service, which keeps the store), an open ``Client`` or Zenoh
session, or a ``.parquet`` file written by ``afford export``; the columns are the same
either way (``core.experience.table_columns``): ``object``, ``action``, ``effect``, the
keys, ``noun`` and one ``adjective.<pair>`` column per adjective pair as categoricals, the
features ``before.<name>``, ``after.<name>``, ``effect.<name>`` as float64, the ground-truth
poses, and with ``samples=True`` the pose time series. ``frame.attrs`` holds the run's name
and its feature layout.

pandas is an optional extra: ``pip install 'afford[data]'``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from core.experience import table_columns

CATEGORIES = ("object", "action", "effect", "run", "noun")


def _pandas():
    try:
        import pandas
    except ImportError:  # the optional extra is not installed
        raise ImportError(
            "afford.experiment.data needs pandas: pip install 'afford[data]' (or pandas>=2)"
        ) from None
    return pandas


def _typed(frame, run: str, layout: list[str]):
    for column in frame.columns:
        if column in CATEGORIES or column.startswith("adjective."):
            frame[column] = frame[column].astype("category")
    frame.attrs["run"] = run
    frame.attrs["layout"] = list(layout)
    return frame


def load_run(source: Any, run: str = "", samples: bool = False):
    """The run ``run`` (default: the newest) as a DataFrame, a row per interaction."""
    pd = _pandas()
    if isinstance(source, (str, Path)) and str(source).endswith(".parquet"):
        return read_parquet(source, samples)
    from services.common.client import Client
    from services.common.experience import iter_run

    owned = None
    if isinstance(source, Client):
        client = source
    elif isinstance(source, str):
        if "/" not in source or Path(source).exists():
            raise ValueError(
                f"load_run: {source!r} is neither a router endpoint (tcp/HOST:PORT) nor a "
                ".parquet file (afford export RUN.parquet)"
            )
        client = owned = Client(source)
    else:  # an open Zenoh session
        client = Client(source)
    try:
        name, layout, items = iter_run(client.affordance, run, samples=samples)
        frame = pd.DataFrame(table_columns(layout, items, samples=samples))
    finally:
        if owned is not None:
            owned.close()
    return _typed(frame, name, layout)


def read_parquet(path: str | Path, samples: bool = True):
    """A run exported by ``afford export RUN.parquet``, typed as ``load_run`` types it."""
    _pandas()  # table.to_pandas needs it: say so clearly when it is missing
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    meta = table.schema.metadata or {}
    if b"layout" not in meta:
        raise ValueError(f"{path}: not an afford export (no feature layout in its metadata)")
    if not samples and "samples" in table.column_names:
        table = table.drop(["samples"])
    frame = table.to_pandas()
    for column in ("truth.before.pos", "truth.before.orn", "truth.after.pos", "truth.after.orn"):
        if column in frame:  # lists, as load_run gives them (pyarrow gives arrays)
            frame[column] = [None if v is None else list(v) for v in frame[column]]
    if "samples" in frame:
        frame["samples"] = [list(v) for v in frame["samples"]]
    layout = json.loads(meta[b"layout"])
    return _typed(frame, meta.get(b"run", b"").decode(), layout)
