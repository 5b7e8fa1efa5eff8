"""The package's layers (docs/architecture.md): imports flow one way, from the front door down to
the geometry, and no module takes part in an import cycle.

The walk reads every ``import`` of every module of ``flexcrane_cli`` with the AST, including the
imports inside functions (they run too, only later), and resolves relative imports. Imports
under ``if TYPE_CHECKING:`` (type names for readers and linters, never run) must not point
upward either, but do not count as a cycle. It is a test of the code's shape, not of its
physics."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "flexcrane_cli"

#: Layers from the bottom up: a module may import its own layer and the layers below it.
LAYERS = ("base", "geometry", "config", "model", "dynamics", "charts", "io", "run",
          "front")
#: Modules of the top level that are not a subpackage: their layer.
TOP_LEVEL = {"_version": "base", "data": "base", "api": "front", "cli": "front",
             "cli_lift_check": "front",
             "cli_simulate": "front", "__init__": "front"}


def module_name(path: Path, package: Path = PACKAGE) -> str:
    rel = path.relative_to(package.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def layer_of(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "front"
    head = parts[1]
    if head in TOP_LEVEL:
        return TOP_LEVEL[head]
    assert head in LAYERS, f"{module}: {head!r} is no layer of {LAYERS}"
    return head


def _type_checking_nodes(tree) -> set[int]:
    """ids of the nodes inside ``if TYPE_CHECKING:`` blocks."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            out.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return out


def imported_modules(path: Path, package: Path = PACKAGE, type_checking: bool = True) -> set[str]:
    """Every flexcrane_cli module that a file imports, anywhere in the file (without the
    ``TYPE_CHECKING`` imports if ``type_checking`` is false)."""
    me = module_name(path, package)
    is_pkg = path.name == "__init__.py"
    base = me.split(".") if is_pkg else me.split(".")[:-1]
    out: set[str] = set()
    tree = ast.parse(path.read_text())
    skip = set() if type_checking else _type_checking_nodes(tree)
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "flexcrane_cli")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[: len(base) - (node.level - 1)]
                target = ".".join(anchor + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "flexcrane_cli":
                continue
            for a in node.names:  # `from pkg import module` imports the module
                sub = f"{target}.{a.name}"
                out.add(sub if _exists(sub, package) else target)
    out.discard(me)
    return out


def _exists(module: str, package: Path = PACKAGE) -> bool:
    p = package.parent / Path(*module.split("."))
    return p.with_suffix(".py").exists() or (p / "__init__.py").exists()


def graph(type_checking: bool = True) -> dict[str, set[str]]:
    return {module_name(p): imported_modules(p, type_checking=type_checking)
            for p in sorted(PACKAGE.rglob("*.py"))}


def upward_imports(g: dict[str, set[str]]) -> list[str]:
    rank = {name: i for i, name in enumerate(LAYERS)}
    bad = []
    for mod, deps in g.items():
        for dep in deps:
            if dep == "flexcrane_cli" and mod.count(".") >= 1:
                bad.append(f"{mod} imports the front door flexcrane_cli")
            elif rank[layer_of(dep)] > rank[layer_of(mod)]:
                bad.append(f"{mod} ({layer_of(mod)}) imports {dep} ({layer_of(dep)})")
    return sorted(bad)


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in g:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in g:
        if v not in index:
            visit(v)
    return out


def test_imports_flow_down_the_layers():
    assert upward_imports(graph()) == []


def test_no_import_cycles():
    assert cycles(graph(type_checking=False)) == []


def test_every_module_is_in_a_layer():
    for mod in graph():
        assert layer_of(mod) in LAYERS


def test_no_module_over_800_lines():
    long = {module_name(p): n for p in PACKAGE.rglob("*.py")
            if (n := len(p.read_text().splitlines())) > 800}
    assert long == {}


@pytest.mark.parametrize("case", ["upward", "cycle", "function-level"])
def test_the_walk_finds_what_it_must(case, tmp_path):
    """The checks above can fail: a planted upward import, a cycle and an import inside a
    function are all found (on a copy of the walk's input, not on the package)."""
    g = {"flexcrane_cli.model.crane": {"flexcrane_cli.geometry.linkage"},
         "flexcrane_cli.geometry.linkage": set(), "flexcrane_cli.charts.chart": set()}
    if case == "upward":
        g["flexcrane_cli.model.crane"].add("flexcrane_cli.charts.chart")
        assert upward_imports(g) == ["flexcrane_cli.model.crane (model) imports "
                                     "flexcrane_cli.charts.chart (charts)"]
    elif case == "cycle":
        g["flexcrane_cli.geometry.linkage"].add("flexcrane_cli.model.crane")
        assert cycles(g) == [["flexcrane_cli.geometry.linkage", "flexcrane_cli.model.crane"]]
    else:
        pkg = tmp_path / "flexcrane_cli" / "model"
        pkg.mkdir(parents=True)
        f = pkg / "crane.py"
        f.write_text("def build():\n    from ..charts.chart import x\n    return x\n")
        (tmp_path / "flexcrane_cli" / "charts").mkdir()
        (tmp_path / "flexcrane_cli" / "charts" / "chart.py").write_text("x = 1\n")
        deps = imported_modules(f, tmp_path / "flexcrane_cli")
        assert deps == {"flexcrane_cli.charts.chart"}
        g["flexcrane_cli.model.crane"] = deps
        assert upward_imports(g) != []
