"""The page as a whole: every table also as a CSV file, and a check that every image of
the page decodes (the browser test reads it)."""

from __future__ import annotations

import csv
from html.parser import HTMLParser
from pathlib import Path

# after load, the page writes what became of its images into #image-check (a browser test
# reads it with --dump-dom): "images N, broken M: names"
IMAGE_CHECK = (
    '<p id="image-check">images not checked (no script)</p><script>'
    "window.addEventListener('load',()=>{const imgs=[...document.images];"
    "const bad=imgs.filter(i=>!i.complete||i.naturalWidth===0).map(i=>i.getAttribute('src'));"
    "document.getElementById('image-check').textContent="
    "`images ${imgs.length}, broken ${bad.length}: ${bad.join(' ')}`;});</script>"
)


class _Tables(HTMLParser):
    """The cells of every <table> of a page, row by row."""

    def __init__(self):
        super().__init__()
        self.tables: list[list[list[str]]] = []
        self.cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr" and self.tables:
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self.cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self.cell is not None and self.tables:
            self.tables[-1][-1].append("".join(self.cell).strip())
            self.cell = None

    def handle_data(self, data):
        if self.cell is not None:
            self.cell.append(data)


def write_csvs(page: str, out: Path) -> str:
    """Every table of ``page`` as ``table-NN.csv`` in ``out``; the page with a link to each
    file after its table."""
    parser = _Tables()
    parser.feed(page)
    for n, rows in enumerate(parser.tables, start=1):
        with open(out / f"table-{n:02d}.csv", "w", newline="") as handle:
            csv.writer(handle).writerows(rows)
    parts = page.split("</table>")
    linked = [
        part + f'</table><p class="csv"><a href="table-{n:02d}.csv">table-{n:02d}.csv</a></p>'
        for n, part in enumerate(parts[:-1], start=1)
    ]
    return "".join(linked) + parts[-1]
