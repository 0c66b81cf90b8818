"""The package's imports follow the layer table of its docstring (issue 13).

Every module's imports are read with ``ast``, function-local ones included
and ``if TYPE_CHECKING:`` blocks excluded (annotations only, never run).  A
module may import from lower layers and from its own layer; groups side by
side on one line of the table do not import each other; and the graph of
package-internal imports has no cycle.
"""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

import pytest

import parallel_lqr

PACKAGE = Path(parallel_lqr.__file__).resolve().parent
ROOT = PACKAGE.parent
FACADE = "__init__"


def layer_table(doc: str) -> dict[str, tuple[int, str]]:
    """Module -> (layer number, group name) from the ``Layers`` section of the docstring."""
    section = doc.split("Layers\n------\n", 1)[1]
    table: dict[str, tuple[int, str]] = {}
    for line in section.splitlines():
        match = re.match(r"^(\d+)\.\s+(.+)$", line.strip())
        if not match:
            continue
        level = int(match.group(1))
        for group in match.group(2).split("|"):
            name, _, members = group.strip().rpartition(":")
            for module in members.split(","):
                module = module.strip()
                assert module not in table, f"{module} appears twice in the layer table"
                table[module] = (level, name.strip() or module)
    return table


LAYERS = layer_table(parallel_lqr.__doc__ or "")


def package_modules() -> dict[str, Path]:
    """Dotted name (without ``parallel_lqr.``) -> file, for every module of the package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = package_modules()


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def internal_imports(name: str, path: Path) -> list[tuple[str, int]]:
    """Package modules imported by ``name`` (top level of ``parallel_lqr``), with line numbers."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    here = ["parallel_lqr", *name.split(".")] if name != FACADE else ["parallel_lqr"]
    found: list[tuple[str, int]] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append((alias.name, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here if is_package else here[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            for alias in node.names:
                # "from parallel_lqr import planning" imports the submodule planning
                candidate = f"{module}.{alias.name}"
                found.append((candidate if _submodule(candidate) else module, node.lineno))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    out = []
    for module, line in found:
        if module == "parallel_lqr" or module.startswith("parallel_lqr."):
            out.append((module.removeprefix("parallel_lqr").lstrip(".") or FACADE, line))
    return out


def _submodule(dotted: str) -> bool:
    rel = dotted.removeprefix("parallel_lqr.")
    return dotted.startswith("parallel_lqr.") and rel in MODULES


def top(module: str) -> str:
    return module.split(".")[0]


def test_the_layer_table_is_in_the_package_docstring():
    assert LAYERS["errors"][0] == 1
    assert LAYERS["cli"][0] == max(level for level, _ in LAYERS.values())
    # controllers and the simulator sit side by side over the dynamics
    assert LAYERS["lqr"][0] == LAYERS["simulation"][0] > LAYERS["dynamics"][0]
    assert LAYERS["lqr"][1] != LAYERS["simulation"][1]
    assert LAYERS["preload"][0] > LAYERS["lqr"][0]


def test_every_module_has_a_place_in_the_layer_table():
    missing = sorted({top(m) for m in MODULES if m != FACADE} - set(LAYERS))
    assert not missing, (
        f"modules {missing} are not in the layer table of parallel_lqr/__init__.py; "
        "add each to the layer it belongs to"
    )


def test_no_module_imports_against_the_layer_order():
    bad = []
    for name, path in MODULES.items():
        if name == FACADE:
            continue
        level, group = LAYERS.get(top(name), (None, None))
        if level is None:
            continue  # reported by the test above
        for target, line in internal_imports(name, path):
            where = f"parallel_lqr/{path.relative_to(PACKAGE)}:{line}"
            if target == FACADE:
                bad.append(f"{where}: imports the package facade; import the module itself")
                continue
            if top(target) == top(name):
                continue  # within one module or subpackage
            other = LAYERS.get(top(target))
            if other is None:
                bad.append(f"{where}: imports {target}, which is not in the layer table")
            elif other[0] > level:
                bad.append(f"{where}: {name} (layer {level}) imports {target} (layer {other[0]})")
            elif other[0] == level and other[1] != group:
                bad.append(
                    f"{where}: {name} ({group}) imports {target} ({other[1]}), "
                    "which sits beside it in the same layer"
                )
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def test_the_import_graph_has_no_cycle():
    graph = {
        name: {t for t, _ in internal_imports(name, path) if t != name and t in MODULES}
        for name, path in MODULES.items()
        if name != FACADE
    }
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt) :] + [nxt]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)


def test_the_checker_sees_function_local_imports_and_skips_type_checking(tmp_path):
    source = tmp_path / "probe.py"
    source.write_text(
        "from typing import TYPE_CHECKING\n"
        "from parallel_lqr.errors import DynamicsError\n"
        "if TYPE_CHECKING:\n"
        "    from parallel_lqr.cli import main\n"
        "def f():\n"
        "    from parallel_lqr.preload import holding_equilibrium\n"
        "    from . import lqr\n"
    )
    assert [m for m, _ in internal_imports("robot", source)] == ["errors", "preload", "lqr"]


def test_the_curated_api_is_importable_from_the_package():
    for name in parallel_lqr.__all__:
        assert hasattr(parallel_lqr, name), name
    assert len(set(parallel_lqr.__all__)) == len(parallel_lqr.__all__)


def test_every_subpackage_is_listed_for_the_wheel():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    listed = set(config["tool"]["setuptools"]["packages"])
    subpackages = {
        "parallel_lqr"
        + ("." + ".".join(p.parent.relative_to(PACKAGE).parts) if p.parent != PACKAGE else "")
        for p in PACKAGE.rglob("__init__.py")
    }
    assert subpackages <= listed, (
        f"add {sorted(subpackages - listed)} to [tool.setuptools] packages"
    )
