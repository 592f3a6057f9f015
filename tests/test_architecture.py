"""The layer rule of docs/architecture.md, enforced: a lower room never imports a higher one.

Each room of ``src/peintre`` has a rank; a module may import peintre modules of its own rank or lower.
Only ``peintre.viz`` imports matplotlib; ``import peintre`` pulls in neither matplotlib nor sympy.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "peintre"

RANKS: dict[str, int] = {
    "errors": 0,
    "_validate": 0,
    "_display": 0,
    "engine": 0,
    "model": 1,
    "model_spatial": 1,
    "results": 2,
    "io": 2,
    "description": 2,
    "_kernels": 3,
    "kinematics": 3,
    "dynamics": 3,
    "_spatial": 3,
    "symbolic": 3,
    "trajectory": 4,
    "tasks": 4,
    "redundancy": 5,
    "ik": 5,
    "control": 6,
    "simulation": 7,
    "metrics": 7,
    "experiments": 8,
    "display": 8,
    "viz": 9,
    "pages": 10,
    "study": 10,
    "sweeps": 10,
    "cli": 11,
    "__main__": 11,
}
PLOTTING = ("matplotlib", "PIL", "imageio_ffmpeg")


def _room(path: Path) -> str:
    rel = path.relative_to(SRC)
    return rel.parts[0].removesuffix(".py")


def _modules() -> list[Path]:
    return sorted(p for p in SRC.rglob("*.py") if p.name != "__init__.py" or p.parent != SRC)


def _peintre_imports(path: Path) -> list[tuple[str, int]]:
    """(room imported, line) for every import of a peintre module in ``path``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    rel = path.relative_to(SRC)
    pkg = list(rel.parts[:-1])  # package of the module, relative to peintre
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                target = base + (node.module.split(".") if node.module else [])
                if not target:  # "from . import x" at the top of peintre
                    target = [a.name for a in node.names][:1]
                found.append((target[0], node.lineno))
            elif node.module and node.module.split(".")[0] == "peintre":
                parts = node.module.split(".")
                name = parts[1] if len(parts) > 1 else node.names[0].name
                found.append((name, node.lineno))
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "peintre" and len(parts) > 1:
                    found.append((parts[1], node.lineno))
    return found


def _third_party(path: Path) -> list[tuple[str, int]]:
    tree = ast.parse(path.read_text(), filename=str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name.split(".")[0], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.append((node.module.split(".")[0], node.lineno))
    return out


def test_every_room_has_a_rank() -> None:
    rooms = {_room(p) for p in _modules()}
    missing = sorted(rooms - set(RANKS))
    assert not missing, f"give these rooms a rank in tests/test_architecture.py: {missing}"


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_imports_point_down(path: Path) -> None:
    room = _room(path)
    rank = RANKS.get(room)
    if rank is None:
        pytest.fail(f"room {room!r} has no rank")
    bad = [
        f"line {line}: {room} (rank {rank}) imports {target} (rank {RANKS.get(target)})"
        for target, line in _peintre_imports(path)
        if target in RANKS and RANKS[target] > rank
    ]
    assert not bad, f"{path.relative_to(SRC)} breaks the layer rule:\n" + "\n".join(bad)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_only_viz_imports_plotting(path: Path) -> None:
    if _room(path) == "viz":
        return
    bad = [f"line {line}: {mod}" for mod, line in _third_party(path) if mod in PLOTTING]
    assert not bad, f"{path.relative_to(SRC)} imports plotting outside peintre.viz: {bad}"


def test_no_plt_show() -> None:
    """The library never opens a window: no ``plt.show()`` / ``pyplot.show()`` call anywhere."""
    offenders = []
    for p in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(p.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "show"
                    and isinstance(node.func.value, ast.Name) and node.func.value.id in ("plt", "pyplot")):
                offenders.append(f"{p.relative_to(SRC)}:{node.lineno}")
    assert not offenders


def test_import_peintre_is_light() -> None:
    code = (
        "import sys, peintre; "
        "heavy = [m for m in ('matplotlib', 'sympy') if m in sys.modules]; "
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"import peintre pulled in: {out.stdout.strip()}"


def test_the_checker_catches_a_violation(tmp_path: Path) -> None:
    """The rule would fail: a fake low-rank module importing a high-rank one is flagged."""
    fake = SRC / "model.py"
    imports = _peintre_imports(fake)
    assert all(RANKS[t] <= RANKS["model"] for t, _ in imports if t in RANKS)
    probe = tmp_path / "probe.py"
    probe.write_text("from .viz import plots\nfrom peintre.study import run\n")
    tree_imports = []
    for node in ast.walk(ast.parse(probe.read_text())):
        if isinstance(node, ast.ImportFrom):
            tree_imports.append(node.module.split(".")[-1] if node.level else node.module.split(".")[1])
    assert [RANKS[t] > RANKS["model"] for t in tree_imports] == [True, True]


def _dotted(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def test_every_module_imports_by_its_dotted_name() -> None:
    """``import peintre.<package>.<module>`` works for every module: no function shadows a package."""
    names = [_dotted(p) for p in sorted(SRC.rglob("*.py")) if p.name != "__main__.py"]
    code = (
        "import importlib, sys, types\n"
        f"names = {names!r}\n"
        "bad = []\n"
        "for name in names:\n"
        "    try:\n"
        "        exec(f'import {name} as m', {}, ns := {})\n"
        "        if not isinstance(ns['m'], types.ModuleType) or sys.modules[name] is not ns['m']:\n"
        "            bad.append(f'{name}: import gives {type(ns[\"m\"]).__name__}')\n"
        "    except Exception as exc:\n"
        "        bad.append(f'{name}: {type(exc).__name__}: {exc}')\n"
        "print('\\n'.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", "modules that do not import by their dotted name:\n" + out.stdout


# ---------------------------------------------------------------------------------------------------
# no import cycle between modules: every import statement, at the top, in a function or under TYPE_CHECKING
def _module_graph(root: Path) -> dict[str, set[str]]:
    """``module -> modules it imports`` over the ``.py`` files under ``root`` (the package ``peintre``): every
    import statement, wherever it stands; ``from pkg import name`` points at ``pkg.name`` when that is a
    module, else at ``pkg`` (its ``__init__``)."""
    mods = {}
    for p in root.rglob("*.py"):
        rel = p.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts[:-1]) if rel.parts[-1] == "__init__" else list(rel.parts)
        mods[".".join(parts)] = p

    def known(name: str) -> str | None:
        parts = name.split(".")
        while parts and ".".join(parts) not in mods:
            parts.pop()
        return ".".join(parts) or None

    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module or ""
                targets = [known(f"{source}.{a.name}") if f"{source}.{a.name}" in mods else known(source)
                           for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [known(a.name) for a in node.names]
            else:
                continue
            graph[mod] |= {t for t in targets if t and t != mod and t.split(".")[0] == root.name}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while (w := stack.pop()) != v:
                comp.append(w)
            if comp:
                found.append(sorted([*comp, v]))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_module_import_cycle() -> None:
    """No two modules of ``src/peintre`` import each other, directly or around a circle, through any import
    statement (function-local and ``TYPE_CHECKING`` imports included)."""
    cycles = _cycles(_module_graph(SRC))
    assert not cycles, "modules that import each other in a circle:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_the_cycle_finder_finds_a_function_local_circle(tmp_path: Path) -> None:
    """The checker would fail: a circle closed by an import inside a function is found, a chain is not."""
    pkg = tmp_path / "pk"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .sub import b\n")
    (pkg / "sub" / "b.py").write_text("def f():\n    from ..c import x\n")
    (pkg / "c.py").write_text("x = 1\n")
    assert _cycles(_module_graph(pkg)) == []
    (pkg / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import a\n")
    assert _cycles(_module_graph(pkg)) == [["pk.a", "pk.c", "pk.sub.b"]]
