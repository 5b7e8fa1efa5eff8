"""Reading the numeric tables of the docs pages, so that tests can hold a page's numbers
against what the product computes."""
from __future__ import annotations

from pathlib import Path


def numeric_table(path: Path, first_header: str) -> tuple[list[str], list[list[float]]]:
    """The header and the numeric rows of the markdown table of ``path`` whose header row starts
    with ``| <first_header> |``: the rows up to the first one with another number of cells or a
    first cell that is not a number."""
    lines = [ln for ln in path.read_text().splitlines() if ln.startswith("| ")]
    head = next(i for i, ln in enumerate(lines) if ln.startswith(f"| {first_header} |"))
    cols = [c.strip() for c in lines[head].strip("|").split("|")]
    rows = []
    for ln in lines[head + 1:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if len(cells) != len(cols) or not cells[0][0].isdigit():
            break
        rows.append([float(c) for c in cells])
    return cols, rows
