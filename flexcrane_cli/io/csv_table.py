"""CSV text of a table held as columns (name → 1-D array), without pandas.

``simulate --no-plots`` writes one table, ``history.csv``; importing pandas for it cost about a
third of the command's start-up (docs/speed.md, issue 22). The text is the one
``pandas.DataFrame(columns).to_csv(index=False, float_format=..., lineterminator="\\n")``
writes (tests/test_csv_table.py compares the two): floats through ``float_format``, NaN as an
empty field, booleans as ``True``/``False``, integers in full, a field with a comma, a quote or
a line break quoted (the csv module's minimal quoting).
"""
from __future__ import annotations

import csv
import io
from collections.abc import Mapping

import numpy as np


#: joins the values of a column for one format operation; not in any formatted number
_SEP = "\x1f"


def _column_text(values, float_format: str) -> list[str]:
    a = np.asarray(values)
    if a.ndim != 1:
        raise ValueError(f"a column must be 1-D, got shape {a.shape}")
    if a.dtype == bool:
        return ["True" if v else "False" for v in a.tolist()]
    if a.dtype.kind in "iu":
        return [str(v) for v in a.tolist()]
    if a.dtype.kind == "f":  # one format operation for the column (the same text per value)
        text = (_SEP.join([float_format] * len(a)) % tuple(a.tolist())).split(_SEP) if len(a) else []
        for i in np.flatnonzero(np.isnan(a)):
            text[i] = ""
        return text
    raise TypeError(f"column of dtype {a.dtype}: only float, int and bool columns are written")


def csv_text(columns: Mapping[str, object], float_format: str = "%.10g") -> str:
    """The CSV text of ``columns`` (equal lengths), a header line first, '\\n' line ends."""
    names = list(columns)
    texts = [_column_text(columns[n], float_format) for n in names]
    lengths = {len(t) for t in texts}
    if len(lengths) > 1:
        raise ValueError(f"columns of unequal lengths {sorted(lengths)}")
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow(names)  # a name may need quoting
    if not texts or not texts[0]:
        return out.getvalue()
    if len(texts) == 1:  # the csv module writes a row of one empty field as "" (not a blank line)
        texts = [['""' if v == "" else v for v in texts[0]]]
    # a number, True/False or an empty field needs no quoting: the rows are plain joins
    return out.getvalue() + "\n".join(map(",".join, zip(*texts))) + "\n"
