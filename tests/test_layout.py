"""The package layout holds: stage packages, few top-level modules, no import cycles, short
modules, and a GUI that uses only the stages' public names."""

from __future__ import annotations

import ast
from pathlib import Path

import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ROOT / "sheetanim"
GUI = ROOT / "gui" / "sheetanim_gui"
STAGES = ("sheet", "registration", "motion", "render", "strokes", "appearance", "animation")


def _module_name(path: Path) -> str:
    parts = list(path.with_suffix("").relative_to(ROOT).parts)
    if parts[0] == "gui":
        parts = parts[1:]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    files = [*LIBRARY.rglob("*.py"), *GUI.rglob("*.py")]
    return {_module_name(p): p for p in files if "__pycache__" not in p.parts}


def _imports(path: Path, modules: dict[str, Path], top_level: bool) -> set[str]:
    """Modules of the project ``path`` imports (at module level only when ``top_level``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = tree.body if top_level else list(ast.walk(tree))
    found: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in modules else node.module)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return {name for name in found if name in modules}


def test_stage_packages_and_few_top_level_modules():
    top = sorted(p.stem for p in LIBRARY.glob("*.py"))
    packages = sorted(p.parent.name for p in LIBRARY.glob("*/__init__.py"))
    assert len(top) <= 12, top
    assert set(STAGES) <= set(packages), packages
    for stage in STAGES:
        doc = ast.get_docstring(ast.parse((LIBRARY / stage / "__init__.py").read_text()))
        assert doc, f"sheetanim/{stage}/__init__.py has no docstring"


def test_no_import_cycle_at_module_level():
    modules = _modules()
    names = sorted(modules)
    index = {name: i for i, name in enumerate(names)}
    edges = [(index[a], index[b]) for a in names
             for b in _imports(modules[a], modules, top_level=True)]
    rows, cols = zip(*edges, strict=True)
    graph = sp.coo_matrix(([1] * len(edges), (rows, cols)), shape=(len(names),) * 2)
    count, labels = connected_components(graph, directed=True, connection="strong")
    cycles = [[names[i] for i in range(len(names)) if labels[i] == c] for c in range(count)]
    assert [c for c in cycles if len(c) > 1] == []


def test_no_module_over_600_lines():
    long = {str(p.relative_to(ROOT)): n for p in _modules().values()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > 600}
    assert long == {}


def test_internal_modules_are_used_only_inside_their_package():
    modules = _modules()
    leaks = []
    for name, path in modules.items():
        for target in _imports(path, modules, top_level=False):
            parts = target.split(".")
            private = [i for i, part in enumerate(parts) if part.startswith("_")
                       and part != "__main__"]
            owner = ".".join(parts[:private[0]]) if private else target
            if private and name != owner and not name.startswith(owner + "."):
                leaks.append(f"{name} -> {target}")
    assert leaks == []


def test_the_app_uses_at_most_15_library_modules():
    modules = _modules()
    used = {target for name, path in modules.items() if name.startswith("sheetanim_gui")
            for target in _imports(path, modules, top_level=False)
            if target.startswith("sheetanim.")}
    assert len(used) <= 15, sorted(used)


def test_the_library_never_imports_qt():
    qt = [str(p.relative_to(ROOT)) for p in LIBRARY.rglob("*.py")
          if any(name.split(".")[0] in {"PySide6", "PyQt5", "PyQt6", "qtpy"}
                 for node in ast.walk(ast.parse(p.read_text(encoding="utf-8")))
                 if isinstance(node, ast.Import | ast.ImportFrom)
                 for name in ([a.name for a in node.names] if isinstance(node, ast.Import)
                              else [node.module or ""]))]
    assert qt == []
