"""Small helpers of the report: finding the newest group of result files, HTML tables."""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import numpy as np


def newest_group(models: Path | list[Path], prefix: str) -> list[dict]:
    """The files ``<prefix>-<hash>-seed<k>.json`` of the newest hash, one per seed, found
    in any of the ``models`` folders; each record gets ``_dir``, the folder it came from."""
    pattern = re.compile(rf"^{re.escape(prefix)}-[0-9a-f]{{16}}-seed\d+\.json$")
    folders = [models] if isinstance(models, Path) else models
    files = [
        p for folder in folders for p in folder.glob(f"{prefix}-*-seed*.json")
        if pattern.match(p.name)
    ]  # fmt: skip
    files.sort(key=lambda p: p.stat().st_mtime)
    if not files:
        return []
    newest = files[-1].name.rsplit("-seed", 1)[0]
    group = [p for p in files if p.name.rsplit("-seed", 1)[0] == newest]
    return [{**json.loads(p.read_text()), "_dir": str(p.parent)} for p in sorted(group)]


def mean_sd(values: list[float]) -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "–"
    if len(values) == 1:
        return f"{values[0]:.1f}"
    return f"{np.mean(values):.1f} ± {np.std(values):.1f}"


def guess(guess: dict | None) -> str:
    return "–" if guess is None else f"{guess['label']} ({100 * guess['confidence']:.0f} %)"


def table_html(headers: list[str], rows: list[list], caption: str = "") -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows
    )
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f"<table>{cap}<tr>{head}</tr>{body}</table>"
