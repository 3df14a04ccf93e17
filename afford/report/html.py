"""Small helpers of the report: HTML tables and their cells."""

from __future__ import annotations

import html

import numpy as np

from bus_schema.concept import WordGuess


def mean_sd(values: list[float]) -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "–"
    if len(values) == 1:
        return f"{values[0]:.1f}"
    return f"{np.mean(values):.1f} ± {np.std(values):.1f}"


def guess(guess: WordGuess | None) -> str:
    return "–" if guess is None else f"{guess.label} ({100 * guess.confidence:.0f} %)"


def table_html(headers: list[str], rows: list[list], caption: str = "") -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows
    )
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f"<table>{cap}<tr>{head}</tr>{body}</table>"
