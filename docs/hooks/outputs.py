"""The command outputs shown in the docs, run and compared (or rewritten) from the code.

A ``console`` block in ``docs/*.md`` shows commands (lines starting with
``$ ``) and what they print (the lines after each command).  This tool runs
each command that is shown with an output, in a scratch folder holding a copy
of ``robots/`` and ``examples/``, and compares what it prints with the block.
``tests/test_docs_outputs.py`` runs the comparison; after a change of output,

    python docs/hooks/outputs.py --write

rewrites the blocks with what the code prints now.  Conventions:

- ``parallel-lqr ARGS`` and ``.venv/bin/parallel-lqr ARGS`` run
  ``python -m parallel_lqr ARGS``; ``python ...`` runs this interpreter.
- A last output line ``...`` shows a beginning only: that many lines are compared.
- ``<!-- setup: COMMAND -->`` on the line before a block runs COMMAND first
  (in the same scratch folder), e.g. the script that writes the files a guide uses.
- A command shown without output lines is an example of use and is not run.
- ``<!-- outputs: in order, in one folder -->`` anywhere in a page makes its
  commands one session, as a user would type them: they run in page order in one
  scratch folder, each after every command (and setup) above it, so a command
  sees the files the ones before it wrote.  The tests run each command once in
  that order, reusing the folder; one command alone replays the ones above it.
- Numbers below 1e-9 in magnitude, zero included (a residual of 3.9e-13, or 0 on
  another processor; a singularity measure of 8e-17) are rounding: their digits
  depend on the BLAS and the processor, so any two of them compare equal.  Every
  other character must match.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
TRUNCATED = "..."
IN_ORDER = re.compile(r"<!--\s*outputs:\s*in order")


@dataclass
class Shown:
    """One command shown with its output in a docs page."""

    page: Path
    line: int  # 0-based index of the ``$`` line in the page
    command: str
    expected: list[str]
    truncated: bool
    setup: str | None
    steps: tuple[str, ...] = ()  # in a page run in order: every command up to this one

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line + 1}"


def shown_outputs(pages: list[Path] | None = None) -> list[Shown]:
    """Every command of the docs shown together with its output."""
    out = []
    for page in pages or sorted(DOCS.glob("*.md")):
        text = page.read_text(encoding="utf-8")
        in_order = bool(IN_ORDER.search(text))
        lines = text.splitlines()
        steps: list[str] = []
        i = 0
        while i < len(lines):
            if lines[i].strip() != "```console":
                i += 1
                continue
            match = re.match(r"<!--\s*setup:\s*(.+?)\s*-->", lines[i - 1].strip()) if i else None
            setup = match.group(1) if match else None
            end = next(k for k in range(i + 1, len(lines)) if lines[k].strip() == "```")
            if setup and in_order:
                steps.append(setup)
            k = i + 1
            while k < end:
                if not lines[k].startswith("$ "):
                    k += 1
                    continue
                stop = next((m for m in range(k + 1, end) if lines[m].startswith("$ ")), end)
                body = lines[k + 1 : stop]
                if body:
                    truncated = body[-1].strip() == TRUNCATED
                    expected = body[:-1] if truncated else body
                    command = lines[k][2:]
                    if in_order:
                        steps.append(command)
                        shown = Shown(page, k, command, expected, truncated, None, tuple(steps))
                    else:
                        shown = Shown(page, k, command, expected, truncated, setup)
                    out.append(shown)
                k = stop
            i = end + 1
    return out


def _argv(command: str) -> list[str]:
    words = shlex.split(command, comments=True)
    if words[0] in ("parallel-lqr", ".venv/bin/parallel-lqr"):
        return [sys.executable, "-m", "parallel_lqr", *words[1:]]
    if words[0] in ("python", "python3", ".venv/bin/python"):
        return [sys.executable, *words[1:]]
    raise ValueError(
        f"cannot run {words[0]!r} from the docs; shown commands start with parallel-lqr"
    )


def scratch() -> Path:
    """A new folder with a copy of robots/ and examples/, as a user's checkout would have."""
    folder = Path(tempfile.mkdtemp(prefix="parallel-lqr-docs-"))
    for name in ("robots", "examples"):
        shutil.copytree(ROOT / name, folder / name)
    return folder


_SESSIONS: dict[Path, tuple[Path, tuple[str, ...]]] = {}
"""Page run in order -> its folder and the steps already run there."""


def run(shown: Shown, folder: Path | None = None) -> list[str]:
    """What the command prints (stdout and stderr, as in a terminal), as lines.

    It runs in ``folder`` (default: a new :func:`scratch` folder) after the block's
    setup; in a page run in order, after the commands above it, in the page's
    folder when the commands before it have just run there.
    """
    if shown.steps:
        done = _SESSIONS.get(shown.page)
        if done is not None and shown.steps[: len(done[1])] == done[1]:
            folder, todo = done[0], shown.steps[len(done[1]) :]
        else:
            folder, todo = folder or scratch(), shown.steps
        _SESSIONS[shown.page] = (folder, shown.steps)
    else:
        folder = folder or scratch()
        todo = (*([shown.setup] if shown.setup else []), shown.command)
    env = dict(os.environ, COLUMNS="100", TQDM_DISABLE="1", PYTHONPATH=str(ROOT))
    for command in todo:
        proc = subprocess.run(
            _argv(command),
            cwd=folder,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=600,
        )
    return [line.rstrip() for line in proc.stdout.rstrip("\n").splitlines()]


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _rounding_blind(line: str) -> str:
    """``line`` with every number below 1e-9 in magnitude (rounding, or 0) written as ``~0``."""
    return _NUMBER.sub(lambda m: "~0" if abs(float(m.group())) < 1e-9 else m.group(), line)


def compare(shown: Shown, actual: list[str]) -> bool:
    expected = [_rounding_blind(line.rstrip()) for line in shown.expected]
    actual = [_rounding_blind(line) for line in actual]
    return (actual[: len(expected)] if shown.truncated else actual) == expected


def write(shown: Shown, actual: list[str]) -> None:
    """Replace the block's output of this command with ``actual`` (kept as long if truncated)."""
    lines = shown.page.read_text(encoding="utf-8").splitlines()
    start = shown.line + 1
    new = actual[: len(shown.expected)] + [TRUNCATED] if shown.truncated else actual
    size = len(shown.expected) + (1 if shown.truncated else 0)
    lines[start : start + size] = new
    shown.page.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rewrite the blocks that differ")
    args = parser.parse_args()
    stale = 0
    results = [(shown, run(shown)) for shown in shown_outputs()]  # in page order
    # bottom-up within a page, so that rewriting a block keeps the line numbers above it
    for shown, actual in sorted(results, key=lambda r: (r[0].page, -r[0].line)):
        if compare(shown, actual):
            continue
        stale += 1
        print(f"{shown.where}: {shown.command}: {'rewritten' if args.write else 'differs'}")
        if args.write:
            write(shown, actual)
    return 1 if stale and not args.write else 0


if __name__ == "__main__":
    raise SystemExit(main())
