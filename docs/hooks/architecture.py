"""MkDocs hook: the architecture page's layer picture and module table, made from the code.

``docs/architecture.md`` holds two markers.  ``<!-- layers -->`` becomes a
picture of the layer table of the package docstring (the table that
``tests/test_architecture.py`` checks the imports against), and
``<!-- modules -->`` becomes one row per module of the package with the first
line of its docstring.  Both are read from the source at build time, so the
page cannot fall behind the code.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "parallel_lqr"


def _layers() -> list[tuple[int, str, list[str]]]:
    doc = ast.get_docstring(ast.parse((PACKAGE / "__init__.py").read_text())) or ""
    section = doc.split("Layers\n------\n", 1)[1]
    rows = []
    for line in section.splitlines():
        match = re.match(r"^(\d+)\.\s+(.+)$", line.strip())
        if not match:
            continue
        for group in match.group(2).split("|"):
            name, _, members = group.strip().rpartition(":")
            rows.append(
                (int(match.group(1)), name.strip(), [m.strip() for m in members.split(",")])
            )
    return rows


def _modules() -> dict[str, tuple[Path, str]]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        name = ".".join(parts)
        doc = ast.get_docstring(ast.parse(path.read_text())) or ""
        out[name] = (path, " ".join(doc.split("\n\n", 1)[0].split()))
    return out


def _picture(layers: list[tuple[int, str, list[str]]], modules: dict) -> str:
    by_level: dict[int, list[str]] = {}
    for level, name, members in layers:
        present = [m for m in members if m in modules]
        if present:
            by_level.setdefault(level, []).append(f"{name}: {', '.join(present)}")
    width = max(len(" | ".join(v)) for v in by_level.values()) + 4
    lines = []
    for k, level in enumerate(sorted(by_level, reverse=True)):
        text = " | ".join(by_level[level])
        if k:
            label = "  imports flow downward only" if k == 1 else ""
            lines += [" " * (width // 2) + "|" + label, " " * (width // 2) + "v"]
        lines += [
            "+" + "-" * width + "+",
            f"| {f'{level} {text}':<{width - 1}}|",
            "+" + "-" * width + "+",
        ]
    return "```text\n" + "\n".join(lines) + "\n```"


def _table(layers: list[tuple[int, str, list[str]]], modules: dict) -> str:
    rows = ["| layer | module | what it owns |", "|---|---|---|"]
    seen = set()
    for level, name, members in sorted(layers, key=lambda r: r[0]):
        for top in members:
            for module in sorted(modules):
                if module == top or module.startswith(top + "."):
                    seen.add(module)
                    rows.append(
                        f"| {level} {name} | `parallel_lqr.{module}` | {modules[module][1]} |"
                    )
    for module in sorted(set(modules) - seen - {""}):
        rows.append(f"| - | `parallel_lqr.{module}` | {modules[module][1]} |")
    return "\n".join(rows)


def on_page_markdown(markdown: str, page, **kwargs) -> str:
    if "<!-- layers -->" not in markdown and "<!-- modules -->" not in markdown:
        return markdown
    layers, modules = _layers(), _modules()
    markdown = markdown.replace("<!-- layers -->", _picture(layers, modules))
    return markdown.replace("<!-- modules -->", _table(layers, modules))
