"""The README is the page a newcomer reads in five minutes (issue 18): at most 250 lines, the
two set-up commands and "How to read the chart" on its first screen, every option of every
command in its commands table, and every link of it and of docs/ resolving."""
from __future__ import annotations

import re
from pathlib import Path

import pytest
import typer

from flexcrane_cli.cli import app

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
FIRST_SCREEN_LINES = 50
#: Pages other work of the same round writes (linked by the name agreed for it).
PAGES_OF_OTHER_WORK = {"mutation_testing.md", "slewing_motion.md", "load_cases.md"}


def test_short():
    assert len(README.read_text().splitlines()) <= 250


def test_first_screen_has_the_two_commands_and_how_to_read_the_chart():
    first = "\n".join(README.read_text().splitlines()[:FIRST_SCREEN_LINES])
    assert "    pip install . && crane-chart sweep configs/coles930.yaml" in first
    assert "    pip install -e '.[test]' && pytest" in first
    assert first.index("pip install . &&") < first.index("pip install -e")  # the README's order
    assert "## How to read the chart" in first


def _commands_table() -> dict[str, str]:
    text = README.read_text().split("## Commands", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in text.splitlines():
        m = re.match(r"\| `crane-chart ([a-z-]+)", line)
        if m:
            rows[m.group(1)] = rows.get(m.group(1), "") + line
    return rows


def test_every_option_of_every_command_is_in_the_commands_table():
    """Introspected from the CLI itself: an option added to a command without a word in the
    README fails here."""
    group = typer.main.get_command(app)
    rows = _commands_table()
    missing = []
    for name, command in group.commands.items():
        assert name in rows, f"crane-chart {name} has no row in the README's commands table"
        for param in command.params:
            for opt in getattr(param, "opts", []):
                if opt.startswith("--") and opt != "--help" and opt not in rows[name]:
                    missing.append(f"{name} {opt}")
    assert not missing, f"options missing from the README's commands table: {missing}"


def _links(path: Path):
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", path.read_text()):
        if not re.match(r"[a-z]+:", target):
            yield target


@pytest.mark.parametrize("page", [README, *sorted((ROOT / "docs").glob("*.md"))],
                         ids=lambda p: p.name)
def test_links_resolve(page):
    broken = [t for t in _links(page) if not (page.parent / t).exists()
              and Path(t).name not in PAGES_OF_OTHER_WORK]
    assert not broken, f"{page.name}: broken links {broken}"


def test_every_docs_page_is_listed_in_the_index():
    listed = set(_links(ROOT / "docs" / "index.md"))
    pages = {p.name for p in (ROOT / "docs").glob("*.md")} - {"index.md"}
    assert pages <= listed, f"not in docs/index.md: {sorted(pages - listed)}"
