"""The curated physics mutants of benchmarks/mutants.py stay applicable (docs/mutation_testing.md):
every mutation's text is in its file exactly as often as stated, every named test exists. A
change of a mutated line must update the mutant (its ``old`` text), not silently drop it."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _mutants():
    name = "flexcrane_benchmarks_mutants"
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / "mutants.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def test_every_mutant_applies_and_names_existing_tests():
    mod = _mutants()
    ids = [m.id for m in mod.MUTANTS]
    assert len(ids) == len(set(ids)) and len(ids) >= 35
    assert {"B1", "B2", "B3", "B4", "B5"} <= set(ids)  # the blind spots of issue 23
    stale = [f"{m.id}: {m.path} holds its 'old' text {(ROOT / m.path).read_text().count(m.old)} "
             f"times, not {m.count}" for m in mod.MUTANTS
             if (ROOT / m.path).read_text().count(m.old) != m.count]
    assert stale == [], "update these mutants in benchmarks/mutants.py: " + "; ".join(stale)
    for m in mod.MUTANTS:
        assert m.old != m.new and m.area in mod.TESTS, m.id
    for files in mod.TESTS.values():
        assert all((ROOT / f).is_file() for f in files), files
    for node in mod.NOT_INDEPENDENT:
        path, name = node.split("::")
        assert f"def {name}(" in (ROOT / path).read_text(), node
