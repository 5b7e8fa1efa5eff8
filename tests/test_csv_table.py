"""io/csv_table.py writes the text pandas' ``to_csv`` writes (the reference here), so that
``simulate`` can write history.csv without importing pandas (docs/speed.md, issue 22)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from flexcrane_cli.api import load_crane
from flexcrane_cli.io.csv_table import csv_text


def _pandas_text(cols, float_format="%.10g"):
    return pd.DataFrame(cols).to_csv(index=False, float_format=float_format, lineterminator="\n")


def test_edge_values_as_pandas_writes_them():
    floats = np.array([0.0, -0.0, 1.0, -2.5, 1e-300, 5e-324, 1.7976931348623157e308, np.nan,
                       np.inf, -np.inf, 123456789.123456789, 1 / 3, 2.0**53, -1e-7])
    cols = {"x_m": floats, "flag": np.arange(len(floats)) % 3 == 0,
            "count": np.arange(len(floats), dtype=np.int64) - 7,
            "with,comma": np.linspace(0, 1, len(floats)), 'quote"d': floats[::-1]}
    for fmt in ("%.10g", "%.6g", "%.3f"):
        assert csv_text(cols, fmt) == _pandas_text(cols, fmt)


def test_a_simulate_history_as_pandas_writes_it():
    """The whole history.csv of a rigid run with the footprint's pad columns: same text."""
    cols = load_crane(None, rigid=True).simulate(time_s=10).history_columns
    assert any(k.startswith("pad_") for k in cols) and any(k.startswith("flag_") for k in cols)
    assert csv_text(cols) == _pandas_text(cols)


def test_empty_table_and_bad_columns():
    assert csv_text({"a": np.zeros(0)}) == _pandas_text({"a": np.zeros(0)})
    assert csv_text({}) == _pandas_text({})
    for cols in ({"a": np.array([np.nan, 1.0, np.nan])},  # one column: an empty field is ""
                 {"a": np.array([np.nan]), "b": np.array([np.nan])}):  # two: a bare comma
        assert csv_text(cols) == _pandas_text(cols)
    with pytest.raises(ValueError, match="unequal lengths"):
        csv_text({"a": np.zeros(2), "b": np.zeros(3)})
    with pytest.raises(ValueError, match="1-D"):
        csv_text({"a": np.zeros((2, 2))})
    with pytest.raises(TypeError, match="dtype"):
        csv_text({"a": np.array(["x", "y"])})
