"""Generated bad input, as a hostile user would give it: every case states its outcome.

Each case writes its files into ``tmp_path`` and runs the command line in
process (``parallel_lqr.cli.main``), under a wall-clock alarm so a hang fails
the test instead of the suite.  The expected outcome is either

* exit status 2 with exactly one line on standard error that matches a
  pattern naming the file, key or option at fault, or
* a correct success (exit 0, and a check of what was written).

No case may print a traceback, hang, or write over one of its inputs.  A few
cases run as real subprocesses to prove the exit status seen by a shell.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from parallel_lqr.cli import main

from .conftest import FIVE_BAR, ROOT

URDF = FIVE_BAR.parent / "five_bar.urdf"
THROW = FIVE_BAR.parent / "throw.npz"
YAML_TEXT = FIVE_BAR.read_text()
URDF_TEXT = URDF.read_text()
HEADER = "t,q:q1,q:q2,q:q5,q:q4,v:q1,v:q2,v:q5,v:q4,u:q1,u:q5"
BIG = "9" * 400
NEST = 100_000
TIMEOUT = 60  # [s] per in-process case: a hang fails the case


class Hang(BaseException):
    """Raised by the alarm: not an Exception, so the CLI's error boundary cannot eat it."""


@dataclass(frozen=True)
class Case:
    """One generated input and its expected outcome.

    ``build(tmp)`` writes the files and returns the command line; ``code`` is the
    expected exit status; ``match`` a pattern the stderr line must match (exit 2)
    or contain (exit 0, e.g. a warning); ``after(tmp, out)`` further checks.
    """

    id: str
    build: Callable[[Path], list[str]]
    code: int = 2
    match: str = ""
    after: Callable[[Path, str], None] | None = None


# ------------------------------------------------------------ generators
def robot(tmp: Path, yaml_text: str | None = None, urdf_text: str | None = None) -> Path:
    """The five-bar in ``tmp``, with its YAML and URDF text optionally replaced."""
    (tmp / "five_bar.urdf").write_text(URDF_TEXT if urdf_text is None else urdf_text)
    path = tmp / "robot.yaml"
    path.write_text(YAML_TEXT if yaml_text is None else yaml_text)
    return path


def yaml_sub(old: str, new: str, count: int = 1) -> Callable[[Path], list[str]]:
    """``check`` on the five-bar YAML with one textual change."""
    assert old in YAML_TEXT, old

    def build(tmp: Path) -> list[str]:
        return ["check", str(robot(tmp, YAML_TEXT.replace(old, new, count))), "--json"]

    return build


def yaml_raw(text: str | bytes) -> Callable[[Path], list[str]]:
    def build(tmp: Path) -> list[str]:
        path = robot(tmp)
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text)
        return ["check", str(path)]

    return build


def yaml_append(extra: str) -> Callable[[Path], list[str]]:
    return yaml_raw(YAML_TEXT + extra)


def urdf_sub(pattern: str, new: str, count: int = 1) -> Callable[[Path], list[str]]:
    """``check`` on the five-bar with one regex substitution in its URDF."""
    assert re.search(pattern, URDF_TEXT), pattern

    def build(tmp: Path) -> list[str]:
        text = re.sub(pattern, new, URDF_TEXT, count=count)
        return ["check", str(robot(tmp, urdf_text=text))]

    return build


def urdf_raw(text: str | bytes) -> Callable[[Path], list[str]]:
    def build(tmp: Path) -> list[str]:
        path = robot(tmp)
        if isinstance(text, bytes):
            (tmp / "five_bar.urdf").write_bytes(text)
        else:
            (tmp / "five_bar.urdf").write_text(text)
        return ["check", str(path)]

    return build


def throw(n: int = 300) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    with np.load(THROW) as f:
        return f["times"][:n].copy(), f["states"][:n].copy(), f["actions"][:n].copy()


def csv_text(times, states, actions, header: str = HEADER) -> str:
    rows = np.column_stack([times, states, actions])
    body = "\n".join(",".join(repr(float(v)) for v in row) for row in rows)
    return (header + "\n" if header is not None else "") + body + "\n"


def view_traj(write: Callable[[Path], Path], *, html: bool = True) -> Callable[[Path], list[str]]:
    """``view --trajectory FILE --html OUT`` on the five-bar, FILE written by ``write``."""

    def build(tmp: Path) -> list[str]:
        yaml_path = robot(tmp)
        return [
            "view",
            str(yaml_path),
            "--trajectory",
            str(write(tmp)),
            "--html",
            str(tmp / "v.html"),
        ]

    return build


def traj_csv(
    mutate: Callable[[np.ndarray, np.ndarray, np.ndarray], str],
) -> Callable[[Path], list[str]]:
    def write(tmp: Path) -> Path:
        path = tmp / "ref.csv"
        path.write_text(mutate(*throw()))
        return path

    return view_traj(write)


def traj_npz(arrays: Callable[[], dict], name: str = "ref.npz") -> Callable[[Path], list[str]]:
    def write(tmp: Path) -> Path:
        path = tmp / name
        with open(path, "wb") as f:
            np.savez(f, **arrays())
        return path

    return view_traj(write)


def traj_bytes(data: bytes, name: str = "ref.npz") -> Callable[[Path], list[str]]:
    def write(tmp: Path) -> Path:
        path = tmp / name
        path.write_bytes(data)
        return path

    return view_traj(write)


def good_arrays(**changes) -> Callable[[], dict]:
    def make() -> dict:
        t, x, u = throw()
        out = {"times": t, "states": x, "actions": u}
        out.update({k: v(t, x, u) if callable(v) else v for k, v in changes.items()})
        return {k: v for k, v in out.items() if v is not None}

    return make


def with_row(index: int, column: int, value: float):
    def mutate(t, x, u):
        table = np.column_stack([t, x, u])
        table[index, column] = value
        return csv_text(table[:, 0], table[:, 1:9], table[:, 9:])

    return mutate


def cli(*args: str) -> Callable[[Path], list[str]]:
    """A command on the five-bar in tmp; ``ROBOT``, ``URDF`` and ``TMP`` are substituted."""

    def build(tmp: Path) -> list[str]:
        yaml_path = robot(tmp)
        names = {"ROBOT": str(yaml_path), "URDF": str(tmp / "five_bar.urdf"), "TMP": str(tmp)}
        return [names.get(a, a.replace("TMP", str(tmp))) for a in args]

    return build


def special(kind: str, role: str) -> Callable[[Path], list[str]]:
    """A FIFO, /dev/zero or a folder where a robot, URDF, trajectory or record is expected."""

    def build(tmp: Path) -> list[str]:
        yaml_path = robot(tmp)
        suffix = {"robot": ".yaml", "urdf": ".urdf", "trajectory": ".npz", "csv": ".csv"}.get(
            role, ".npz"
        )
        target = tmp / f"special{suffix}"
        if kind == "fifo":
            os.mkfifo(target)
        elif kind == "zero":
            target.symlink_to("/dev/zero")
        elif kind == "dir":
            target.mkdir()
        if role == "robot":
            return ["check", str(target)]
        if role == "urdf":
            yaml_path.write_text(YAML_TEXT.replace("five_bar.urdf", target.name))
            return ["check", str(yaml_path)]
        if role == "run":
            return ["view", str(yaml_path), "--run", str(target), "--html", str(tmp / "v.html")]
        return ["view", str(yaml_path), "--trajectory", str(target), "--html", str(tmp / "v.html")]

    return build


def unchanged(*names: str) -> Callable[[Path, str], None]:
    """After-check: the five-bar inputs named (robot.yaml, five_bar.urdf, ...) are intact."""
    originals = {"robot.yaml": YAML_TEXT, "five_bar.urdf": URDF_TEXT}

    def check(tmp: Path, _: str) -> None:
        for name in names:
            if name in originals:
                assert (tmp / name).read_text() == originals[name], f"{name} was changed"
            else:
                assert (tmp / name).exists(), f"{name} is gone"

    return check


def strict_json(_: Path, out: str) -> None:
    """After-check: the output is one strict JSON object (no NaN, no Infinity)."""

    def refuse(constant: str) -> None:
        raise AssertionError(f"non-finite JSON value {constant}")

    assert isinstance(json.loads(out, parse_constant=refuse), dict)


# ------------------------------------------------------------ the cases
DESCRIPTION = [
    Case(
        "gravity-nan",
        yaml_sub("-9.81", ".nan"),
        match=r"robot\.yaml: key 'gravity\[1\]': expected a finite number",
    ),
    Case("gravity-inf", yaml_sub("-9.81", ".inf"), match=r"key 'gravity\[1\]': expected a finite"),
    Case(
        "gravity-minus-inf",
        yaml_sub("-9.81", "-.inf"),
        match=r"key 'gravity\[1\]': expected a finite",
    ),
    Case(
        "gravity-400-digits",
        yaml_sub("-9.81", BIG),
        match=r"key 'gravity\[1\]': expected a number of magnitude",
    ),
    Case(
        "gravity-1e400",
        yaml_sub("-9.81", "1.0e+400"),
        match=r"key 'gravity\[1\]': expected a finite",
    ),
    Case(
        "gravity-absurd",
        yaml_sub("-9.81", "-1.0e+7"),
        match=r"key 'gravity\[1\]': expected a number of magnitude at most 1000",
    ),
    Case(
        "gravity-string",
        yaml_sub("-9.81", "down"),
        match=r"key 'gravity\[1\]': expected a number, got 'down'",
    ),
    Case(
        "gravity-two",
        yaml_sub("[0.0, -9.81, 0.0]", "[0.0, -9.81]"),
        match=r"key 'gravity': expected a list of 3",
    ),
    Case(
        "gravity-mapping",
        yaml_sub("[0.0, -9.81, 0.0]", "{y: -9.81}"),
        match=r"key 'gravity': expected a list of 3",
    ),
    Case(
        "gravity-bool",
        yaml_sub("-9.81", "true"),
        match=r"key 'gravity\[1\]': expected a number, got True",
    ),
    Case(
        "offset-nan",
        yaml_sub("offset_a: [0.9, 0.0, 0.0]", "offset_a: [.nan, 0.0, 0.0]"),
        match=r"key 'loop_closures\[0\]\.offset_a\[0\]': expected a finite",
    ),
    Case(
        "offset-inf",
        yaml_sub("offset_b: [0.9, 0.0, 0.0]", "offset_b: [0.9, .inf, 0.0]"),
        match=r"offset_b\[1\]': expected a finite",
    ),
    Case(
        "offset-absurd",
        yaml_sub("offset_a: [0.9, 0.0, 0.0]", "offset_a: [1.0e+5, 0.0, 0.0]"),
        match=r"offset_a\[0\]': expected a number of magnitude",
    ),
    Case(
        "offset-400-digits",
        yaml_sub("offset_a: [0.9, 0.0, 0.0]", f"offset_a: [{BIG}, 0, 0]"),
        match=r"offset_a\[0\]': expected a number of magnitude",
    ),
    Case(
        "offset-string",
        yaml_sub("offset_a: [0.9, 0.0, 0.0]", "offset_a: [a, b, c]"),
        match=r"offset_a\[0\]': expected a number",
    ),
    Case(
        "pose-nan",
        yaml_sub("q1: 1.9798834983170415", "q1: .nan"),
        match=r"key 'poses\.home\.q1': expected a finite",
    ),
    Case(
        "pose-inf",
        yaml_sub("q1: 1.9798834983170415", "q1: -.inf"),
        match=r"key 'poses\.home\.q1': expected a finite",
    ),
    Case(
        "pose-400-digits",
        yaml_sub("q1: 1.9798834983170415", f"q1: {BIG}"),
        match=r"key 'poses\.home\.q1': expected a number of magnitude",
    ),
    Case(
        "pose-bool",
        yaml_sub("q1: 1.9798834983170415", "q1: yes"),
        match=r"key 'poses\.home\.q1': expected a number, got True",
    ),
    Case(
        "pose-string",
        yaml_sub("q1: 1.9798834983170415", "q1: up"),
        match=r"key 'poses\.home\.q1': expected a number",
    ),
    Case(
        "pose-list",
        yaml_sub("q1: 1.9798834983170415", "q1: [1, 2]"),
        match=r"key 'poses\.home\.q1': expected a list of 3 numbers, got \[1, 2\]",
    ),
    Case(
        "pose-rotation-vector-nan",
        yaml_sub("q1: 1.9798834983170415", "q1: [.nan, 0, 0]"),
        match=r"key 'poses\.home\.q1\[0\]': expected a finite number",
    ),
    Case(
        "pose-absurd",
        yaml_sub("q1: 1.9798834983170415", "q1: 1.0e+9"),
        match=r"key 'poses\.home\.q1': expected a number of magnitude",
    ),
    Case(
        "pose-unknown-joint",
        yaml_sub("q1: 1.9798834983170415", "qq: 1.0"),
        match=r"key 'poses\.home\.qq': unknown joint; joints are: q1",
    ),
    Case("pose-not-mapping", yaml_sub("home: {q1", "home: [q1"), match=r"invalid YAML at line \d+"),
    Case(
        "preload-nan",
        yaml_sub("preload: 100.45", "preload: .nan"),
        match=r"key 'poses\.upright\.preload': expected a finite",
    ),
    Case(
        "preload-inf",
        yaml_sub("preload: 100.45", "preload: .inf"),
        match=r"key 'poses\.upright\.preload': expected a finite",
    ),
    Case(
        "preload-string",
        yaml_sub("preload: 100.45", "preload: lots"),
        match=r"key 'poses\.upright\.preload': expected a number",
    ),
    Case(
        "preload-400-digits",
        yaml_sub("preload: 100.45", f"preload: {BIG}"),
        match=r"key 'poses\.upright\.preload': expected a number of magnitude",
    ),
    Case(
        "pose-long-unknown-key",
        yaml_sub("preload: 100.45", "preload: 100.45\n    extra: 1"),
        match=r"key 'poses\.upright\.extra': unknown key",
    ),
    Case(
        "k_u-inf",
        yaml_append("weights: {k_u: .inf}\n"),
        match=r"key 'weights\.k_u': expected a finite number",
    ),
    Case(
        "k_u-nan",
        yaml_append("weights: {k_u: .nan}\n"),
        match=r"key 'weights\.k_u': expected a finite number",
    ),
    Case(
        "k_u-zero",
        yaml_append("weights: {k_u: 0}\n"),
        match=r"key 'weights\.k_u': expected a positive number",
    ),
    Case(
        "k_q-negative",
        yaml_append("weights: {k_q: -1}\n"),
        match=r"key 'weights\.k_q': expected a non-negative number",
    ),
    Case(
        "k_v-inf",
        yaml_append("weights: {k_v: .inf}\n"),
        match=r"key 'weights\.k_v': expected a finite number",
    ),
    Case(
        "k_q-400-digits",
        yaml_append(f"weights: {{k_q: {BIG}}}\n"),
        match=r"key 'weights\.k_q': expected a number of magnitude",
    ),
    Case(
        "weights-unknown",
        yaml_append("weights: {k_x: 1}\n"),
        match=r"key 'weights\.k_x': unknown key; valid keys here are: k_q, k_v, k_u",
    ),
    Case(
        "weights-list",
        yaml_append("weights: [1, 2, 3]\n"),
        match=r"key 'weights': expected a mapping",
    ),
    Case(
        "duplicate-top-key",
        yaml_append("name: again\n"),
        match=r"robot\.yaml: invalid YAML at line \d+, column 1: duplicate key 'name'",
    ),
    Case(
        "duplicate-closure-key",
        yaml_sub(
            "    frame_b: right_distal", "    frame_b: right_distal\n    frame_b: left_distal"
        ),
        match=r"duplicate key 'frame_b'",
    ),
    Case(
        "duplicate-pose",
        yaml_sub("  upright:\n", "  home: {q1: 0}\n  upright:\n"),
        match=r"duplicate key 'home'",
    ),
    Case(
        "duplicate-joint-in-pose",
        yaml_sub("{q1: 1.9798834983170415,", "{q1: 0, q1: 1.9798834983170415,"),
        match=r"duplicate key 'q1'",
    ),
    Case(
        "nested-brackets-100k",
        yaml_raw("name: " + "[" * NEST + "]" * NEST + "\n"),
        match=r"invalid YAML .*nesting deeper than 32",
    ),
    Case(
        "nested-braces-100k",
        yaml_raw("name: " + "{a: " * NEST + "1" + "}" * NEST + "\n"),
        match=r"invalid YAML .*nesting deeper than 32",
    ),
    Case(
        "nested-block-40",
        yaml_raw("".join("  " * i + "a:\n" for i in range(40)) + "  " * 40 + "1\n"),
        match=r"nesting deeper than 32",
    ),
    Case("nested-unclosed-100k", yaml_raw("name: " + "[" * NEST + "\n"), match=r"invalid YAML"),
    Case(
        "alias-bomb",
        yaml_raw(
            'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
            + "".join(
                f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n"
                for p, c in zip("abcdefgh", "bcdefghi", strict=True)
            )
            + "name: *i\n"
        ),
        match=r"invalid YAML .*expands to more than 100000 nodes",
    ),
    Case(
        "alias-bomb-in-value",
        lambda tmp: [
            "check",
            str(
                robot(
                    tmp,
                    "x: &x [a, a, a, a, a, a, a, a, a, a]\n"
                    + "".join(
                        f"x{i}: &x{i} [{', '.join(['*x' if i == 0 else f'*x{i - 1}'] * 10)}]\n"
                        for i in range(6)
                    )
                    + YAML_TEXT.replace("name: five_bar", "name: *x5"),
                )
            ),
        ],
        match=r"expands to more than 100000 nodes",
    ),
    Case(
        "merge-key-bomb",
        yaml_raw(
            "a: &a {k0: 1, k1: 1, k2: 1, k3: 1, k4: 1, k5: 1, k6: 1, k7: 1, k8: 1, k9: 1}\n"
            + "".join(
                f"{c}: &{c} {{<<: [{', '.join([f'*{p}'] * 10)}]}}\n"
                for p, c in zip("abcdef", "bcdefg", strict=True)
            )
        ),
        match=r"expands to more than 100000 nodes",
    ),
    Case(
        "alias-small-is-fine-but-unknown-key",
        yaml_append("extra: &e [1]\nmore: *e\n"),
        match=r"key 'extra': unknown key",
    ),
    Case("recursive-alias", yaml_raw("name: &a [*a]\n"), match=r"recursive alias"),
    Case(
        "huge-quoted-value",
        yaml_sub("name: five_bar", "name: five_bar\nurdf2: '" + "x" * 1_000_000 + "'"),
        match=r"key 'urdf2': unknown key",
    ),
    Case(
        "huge-urdf-value",
        yaml_sub("urdf: five_bar.urdf", "urdf: '" + "x" * 100_000 + "'"),
        match=r"key 'urdf': cannot use the URDF path '/.*\.\.\.xxx.*' \(File name too long\)",
    ),
    Case(
        "huge-unknown-key",
        yaml_append("? " + "k" * 10_000 + "\n: 1\n"),
        match=r"key 'kkkk.*\.\.\.': unknown key",
    ),
    Case(
        "huge-simple-key",
        yaml_append("k" * 10_000 + ": 1\n"),
        match=r"invalid YAML at line \d+, column 10001",
    ),
    Case(
        "huge-list-value",
        yaml_sub("actuated: [q1, q5]", "actuated: [" + ", ".join(["1"] * 50_000) + "]"),
        match=r"key 'actuated': expected a non-empty list of joint names, got \[1, 1, 1",
    ),
    Case("empty-file", yaml_raw(""), match=r"robot\.yaml: expected a mapping .*empty file"),
    Case("only-comment", yaml_raw("# nothing\n"), match=r"expected a mapping .*empty file"),
    Case(
        "top-level-list",
        yaml_raw("- a\n- b\n"),
        match=r"expected a mapping of keys at the top level, got list",
    ),
    Case("top-level-scalar", yaml_raw("42\n"), match=r"got int"),
    Case(
        "invalid-utf8",
        yaml_raw(b"name: \xff\xfe broken\n"),
        match=r"robot\.yaml: cannot read the file \(not UTF-8",
    ),
    Case("nul-bytes", yaml_raw(b"name: a\x00b\n"), match=r"robot\.yaml: invalid YAML"),
    Case(
        "python-tag",
        yaml_raw("name: !!python/object/apply:os.system ['true']\n"),
        match=r"invalid YAML",
    ),
    Case(
        "binary-tag-name",
        yaml_sub("name: five_bar", "name: !!binary aGVsbG8="),
        match=r"key 'name': expected a non-empty string",
    ),
    Case("unhashable-key", yaml_raw("? [a, b]\n: 1\n"), match=r"invalid YAML"),
    Case("tab-indent", yaml_raw("name: x\n\turdf: y\n"), match=r"invalid YAML at line 2"),
    Case(
        "unclosed-bracket",
        yaml_raw("name: [unclosed\nurdf: x\n"),
        match=r"invalid YAML at line \d+",
    ),
    Case(
        "too-large-file",
        yaml_raw("#" + "x" * (17 * 2**20) + "\n"),
        match=r"robot\.yaml: file is \d+ bytes, more than the limit",
    ),
    Case(
        "missing-file",
        lambda tmp: ["check", str(tmp / "nothere.yaml")],
        match=r"nothere\.yaml: file not found",
    ),
    Case(
        "folder-as-robot",
        special("dir", "robot"),
        match=r"special\.yaml: expected a file, got a folder",
    ),
    Case(
        "fifo-as-robot",
        special("fifo", "robot"),
        match=r"special\.yaml: expected a regular file, got a special file \(a device, FIFO or socket\)",
    ),
    Case(
        "dev-zero-as-robot",
        lambda tmp: ["check", "/dev/zero"],
        match=r"/dev/zero: expected a regular file",
    ),
    Case(
        "dev-zero-symlink-as-robot",
        special("zero", "robot"),
        match=r"special\.yaml: expected a regular file",
    ),
    Case(
        "urdf-missing",
        yaml_sub("urdf: five_bar.urdf", "urdf: none.urdf"),
        match=r"key 'urdf': URDF file not found",
    ),
    Case(
        "urdf-is-folder",
        special("dir", "urdf"),
        match=r"key 'urdf': expected a regular file as URDF",
    ),
    Case(
        "urdf-is-fifo",
        special("fifo", "urdf"),
        match=r"key 'urdf': expected a regular file as URDF",
    ),
    Case(
        "urdf-is-dev-zero",
        special("zero", "urdf"),
        match=r"key 'urdf': expected a regular file as URDF",
    ),
    Case(
        "urdf-number",
        yaml_sub("urdf: five_bar.urdf", "urdf: 12"),
        match=r"key 'urdf': expected a file path",
    ),
    Case(
        "actuated-empty",
        yaml_sub("actuated: [q1, q5]", "actuated: []"),
        match=r"key 'actuated': expected a non-empty list",
    ),
    Case(
        "actuated-duplicate",
        yaml_sub("actuated: [q1, q5]", "actuated: [q1, q1]"),
        match=r"key 'actuated': duplicate actuated joints: 'q1'",
    ),
    Case(
        "actuated-unknown",
        yaml_sub("actuated: [q1, q5]", "actuated: [q1, q9]"),
        match=r"key 'actuated\[1\]': unknown joint 'q9'",
    ),
    Case(
        "actuated-fixed",
        yaml_sub("actuated: [q1, q5]", "actuated: [q1, load]"),
        match=r"it is a fixed joint",
    ),
    Case(
        "closures-mapping",
        yaml_sub("loop_closures:\n", "loop_closures: {}\nx_closures:\n"),
        match=r"key 'x_closures': unknown key",
    ),
    Case(
        "closure-type",
        yaml_sub("type: point", "type: hinge"),
        match=r"key 'loop_closures\[0\]\.type': expected 'point' or 'frame'",
    ),
    Case(
        "closure-frame-number",
        yaml_sub("frame_a: left_distal", "frame_a: 3"),
        match=r"key 'loop_closures\[0\]\.frame_a': expected a frame name",
    ),
    Case(
        "closure-unknown-frame",
        yaml_sub("frame_a: left_distal", "frame_a: nowhere"),
        match=r"nowhere",
    ),
    Case(
        "end-effector-list",
        yaml_sub("end_effector: end_effector", "end_effector: [a]"),
        match=r"key 'end_effector': expected a frame name",
    ),
    Case(
        "name-empty",
        yaml_sub("name: five_bar", "name: ''"),
        match=r"key 'name': expected a non-empty string",
    ),
    Case(
        "gepetto-type-count",
        yaml_raw(
            "closed_loop: [[left_distal, right_distal]]\ntype: [3d, 6d]\nname_mot: [q1, q5]\nurdf: five_bar.urdf\n"
        ),
        match=r"key 'type': expected a list of 1 entries",
    ),
    Case(
        "gepetto-type-4d",
        yaml_raw(
            "closed_loop: [[left_distal, right_distal]]\ntype: [4d]\nname_mot: [q1, q5]\nurdf: five_bar.urdf\n"
        ),
        match=r"key 'type\[0\]': expected '3d' or '6d'",
    ),
    Case(
        "unassemblable-pose",
        yaml_sub("offset_a: [0.9, 0.0, 0.0]", "offset_a: [5.0, 0.0, 0.0]"),
        match=r"key 'poses\.home': the loop closures could not be assembled",
    ),
    Case(
        "pose-far-but-assemblable",
        yaml_sub("q1: 1.9798834983170415", "q1: 4.5"),
        code=0,
        after=strict_json,
    ),
]

URDF_CASES = [
    Case(
        "mass-nan",
        urdf_sub(r'<mass value="1.0"/>', '<mass value="nan"/>'),
        match=r"five_bar\.urdf: key 'link end_effector': mass: expected a finite number, got 'nan'",
    ),
    Case(
        "mass-inf",
        urdf_sub(r'<mass value="1.0"/>', '<mass value="inf"/>'),
        match=r"key 'link end_effector': mass: expected a finite",
    ),
    Case(
        "mass-1e400",
        urdf_sub(r'<mass value="1.0"/>', '<mass value="1e400"/>'),
        match=r"mass: expected a finite",
    ),
    Case(
        "mass-negative",
        urdf_sub(r'<mass value="1.0"/>', '<mass value="-1"/>'),
        match=r"key 'link end_effector': mass must be non-negative",
    ),
    Case(
        "mass-text",
        urdf_sub(r'<mass value="1.0"/>', '<mass value="heavy"/>'),
        match=r"mass: expected a number, got 'heavy'",
    ),
    Case(
        "mass-no-value",
        urdf_sub(r'<mass value="1.0"/>', "<mass/>"),
        match=r"mass: missing attribute 'value'",
    ),
    Case(
        "inertial-without-mass",
        urdf_sub(r'<mass value="1.0"/>', ""),
        match=r"key 'link end_effector': <inertial> without <mass>",
    ),
    Case(
        "inertial-without-inertia",
        urdf_sub(r'<inertia ixx="1e-6"[^>]*/>', ""),
        match=r"<inertial> without <inertia>",
    ),
    Case(
        "inertia-negative",
        urdf_sub(r'ixx="0.000133333"', 'ixx="-0.1"'),
        match=r"key 'link left_proximal': inertia must be positive semi-definite",
    ),
    Case(
        "inertia-indefinite",
        urdf_sub(r'ixx="1e-6" ixy="0"', 'ixx="1e-6" ixy="1"'),
        match=r"inertia must be positive semi-definite",
    ),
    Case(
        "inertia-triangle",
        urdf_sub(
            r'ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"',
            'ixx="1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"',
        ),
        match=r"key 'link end_effector': inertia breaks the triangle inequality",
    ),
    Case(
        "inertia-nan", urdf_sub(r'izz="1e-6"', 'izz="nan"'), match=r"inertia izz: expected a finite"
    ),
    Case(
        "inertia-text",
        urdf_sub(r'izz="1e-6"', 'izz="big"'),
        match=r"inertia izz: expected a number",
    ),
    Case(
        "axis-zero",
        urdf_sub(r'<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>'),
        match=r"key 'joint q1': axis xyz is zero",
    ),
    Case(
        "axis-nan",
        urdf_sub(r'<axis xyz="0 0 1"/>', '<axis xyz="0 nan 1"/>'),
        match=r"key 'joint q1': <axis> xyz: expected finite numbers",
    ),
    Case(
        "axis-two-numbers",
        urdf_sub(r'<axis xyz="0 0 1"/>', '<axis xyz="0 1"/>'),
        match=r"<axis> xyz: expected 3 numbers",
    ),
    Case(
        "origin-inf",
        urdf_sub(r'<origin xyz="-0.3236 0 0"', '<origin xyz="-inf 0 0"'),
        match=r"key 'joint q1': <origin> xyz: expected finite",
    ),
    Case(
        "origin-rpy-nan",
        urdf_sub(
            r'<origin xyz="-0.3236 0 0" rpy="0 0 0"', '<origin xyz="-0.3236 0 0" rpy="0 nan 0"'
        ),
        match=r"<origin> rpy: expected finite",
    ),
    Case(
        "inertial-origin-text",
        urdf_sub(r'<origin xyz="0.57 0 0" rpy="0 0 0"/>\s*<mass', '<origin xyz="a b c"/><mass'),
        match=r"key 'link left_proximal': <origin> xyz: expected numbers",
    ),
    Case(
        "duplicate-joint",
        urdf_sub(r'joint name="q2"', 'joint name="q1"'),
        match=r"key 'joint q1': duplicate joint name 'q1'",
    ),
    Case(
        "duplicate-link",
        urdf_sub(r'<link name="right_tip"/>', '<link name="base_link"/>'),
        match=r"key 'link base_link': duplicate link name",
    ),
    Case(
        "kinematic-cycle",
        urdf_sub(
            r"</robot>",
            '<joint name="cycle" type="fixed"><parent link="right_tip"/><child link="end_effector"/></joint></robot>',
        ),
        match=r"key 'joint cycle': link 'end_effector' is already the child of joint 'load'",
    ),
    Case(
        "cycle-no-root",
        urdf_sub(
            r"</robot>",
            '<joint name="cycle" type="fixed"><parent link="right_tip"/><child link="base_link"/></joint></robot>',
        ),
        match=r"expected one tree with one root link, got a kinematic cycle",
    ),
    Case(
        "two-roots",
        urdf_sub(r"</robot>", '<link name="floating_piece"/></robot>'),
        match=r"expected one tree with one root link, got 2 roots",
    ),
    Case(
        "joint-parent-missing",
        urdf_sub(
            r'<parent link="right_distal"/>\s*<child link="right_tip"/>',
            '<parent link="ghost"/><child link="right_tip"/>',
        ),
        match=r"key 'joint right_tip_joint': parent link 'ghost' is not a link",
    ),
    Case(
        "joint-child-missing",
        urdf_sub(r'<child link="right_tip"/>', '<child link="ghost"/>'),
        match=r"child link 'ghost' is not a link",
    ),
    Case(
        "joint-without-child",
        urdf_sub(r'<child link="right_tip"/>', ""),
        match=r"child link None is not a link",
    ),
    Case(
        "joint-type-unknown",
        urdf_sub(r'name="q2" type="revolute"', 'name="q2" type="hinge"'),
        match=r"key 'joint q2': type 'hinge' is not a URDF joint type",
    ),
    Case(
        "joint-type-floating",
        urdf_sub(r'name="q2" type="revolute"', 'name="q2" type="floating"'),
        match=r"key 'joint q2': joint type .* is not supported",
    ),
    Case(
        "joint-no-name",
        urdf_sub(r'<joint name="q2" ', "<joint "),
        match=r"key 'joint\[1\]': the joint has no name",
    ),
    Case(
        "link-no-name",
        urdf_sub(r'<link name="right_tip"/>', "<link/>"),
        match=r"key 'link\[\d+\]': the link has no name",
    ),
    Case(
        "limit-reversed",
        urdf_sub(r'lower="-6.2832" upper="6.2832"', 'lower="1" upper="-1"'),
        match=r"key 'joint q1': limit lower 1 is above upper -1",
    ),
    Case(
        "limit-effort-negative",
        urdf_sub(r'effort="150.0"', 'effort="-150"'),
        match=r"key 'joint q1': limit effort must be non-negative",
    ),
    Case(
        "limit-velocity-nan",
        urdf_sub(r'velocity="30"', 'velocity="nan"'),
        match=r"key 'joint q1': limit velocity: expected a finite",
    ),
    Case(
        "revolute-without-limit",
        urdf_sub(r"<limit[^>]*/>", ""),
        match=r"five_bar\.urdf: the URDF does not parse: Joint \[q1\] is of type REVOLUTE but it does not specify limits",
    ),
    Case(
        "mesh-without-file",
        urdf_sub(r"</link>", "<visual><geometry><mesh/></geometry></visual></link>"),
        match=r"five_bar\.urdf: the URDF parser complained: Mesh must contain a filename",
    ),
    Case(
        "box-two-sizes",
        urdf_sub(r'<box size="0.7672 0.06 0.02"/>', '<box size="1 1"/>'),
        match=r"the URDF parser complained: Parser found 2 elements but 3 expected",
    ),
    Case(
        "not-xml",
        urdf_raw("hello, I am not a robot"),
        match=r"five_bar\.urdf: the URDF does not parse: XML error at line 1",
    ),
    Case("empty-urdf", urdf_raw(""), match=r"five_bar\.urdf: the URDF does not parse"),
    Case(
        "unclosed-xml",
        urdf_raw("<robot name='x'><link name='a'></robot>"),
        match=r"the URDF does not parse: XML error",
    ),
    Case(
        "root-not-robot",
        urdf_raw("<model name='x'/>"),
        match=r"root element is <model>, expected <robot>",
    ),
    Case(
        "xml-entities",
        urdf_raw(
            '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]><robot name="&b;"/>'
        ),
        match=r"XML entity declarations are not accepted",
    ),
    Case(
        "urdf-invalid-utf8",
        urdf_raw(b"<robot name='\xff'/>"),
        match=r"five_bar\.urdf: cannot read the URDF \(not UTF-8",
    ),
    Case(
        "urdf-no-movable-joint",
        urdf_raw("<robot name='x'><link name='a'/></robot>"),
        match=r"the URDF has no movable joint",
    ),
]


def _throw_npz(tmp: Path) -> Path:
    path = tmp / "throw.npz"
    path.write_bytes(THROW.read_bytes())
    return path


def _npy_renamed(tmp: Path) -> Path:
    path = tmp / "ref.npz"
    with open(path, "wb") as f:
        np.save(f, np.zeros((10, 8)))
    return path


def _lying_header(tmp: Path) -> Path:
    """An npz whose states.npy header declares 10^9 x 8 doubles but holds 80 bytes."""
    path = tmp / "ref.npz"
    header = {"descr": "<f8", "fortran_order": False, "shape": (10**9, 8)}
    with zipfile.ZipFile(path, "w") as z:
        with z.open("states.npy", "w") as f:
            np.lib.format.write_array_header_1_0(f, header)
            f.write(b"\0" * 80)
        for name in ("times", "actions"):
            with z.open(f"{name}.npy", "w") as f:
                np.lib.format.write_array(f, np.zeros(10))
    return path


def _zip_bomb(tmp: Path) -> Path:
    """A real zip bomb: 520 MiB of zeros deflated to well under a megabyte."""
    path = tmp / "ref.npz"
    rows = 520 * 2**20 // 64
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        with z.open("states.npy", "w", force_zip64=True) as f:
            np.lib.format.write_array_header_1_0(
                f, {"descr": "<f8", "fortran_order": False, "shape": (rows, 8)}
            )
            chunk = b"\0" * 2**24
            for _ in range(rows * 64 // len(chunk)):
                f.write(chunk)
    assert path.stat().st_size < 2**21
    return path


def _object_array(tmp: Path) -> Path:
    path = tmp / "ref.npz"
    with open(path, "wb") as f:
        np.savez(f, times=np.array([{"a": 1}, 2], dtype=object), states=np.zeros((2, 8)))
    return path


def _extra_member(tmp: Path) -> Path:
    path = tmp / "ref.npz"
    with open(path, "wb") as f:
        t, x, u = throw()
        np.savez(f, times=t, states=x, actions=u)
    with zipfile.ZipFile(path, "a") as z:
        z.writestr("evil.py", "print('hi')")
    return path


def _bad_meta(tmp: Path) -> Path:
    path = tmp / "ref.npz"
    t, x, u = throw()
    with open(path, "wb") as f:
        np.savez(f, times=t, states=x, actions=u, meta=np.array("{not json"))
    return path


def _off_manifold(shift: float) -> Callable[[np.ndarray, np.ndarray, np.ndarray], str]:
    def mutate(t, x, u):
        x = x.copy()
        x[:, 0] += shift
        return csv_text(t, x, u)

    return mutate


def _html_written(tmp: Path, _: str) -> None:
    assert (tmp / "v.html").read_text().startswith("<!DOCTYPE html>")


TRAJECTORY = [
    Case(
        "csv-nan-row",
        traj_csv(with_row(10, 2, np.nan)),
        match=r"ref\.csv: states must be finite; knot 10",
    ),
    Case(
        "csv-inf-action",
        traj_csv(with_row(5, 9, np.inf)),
        match=r"ref\.csv: actions must be finite; knot 5",
    ),
    Case(
        "csv-nan-time",
        traj_csv(with_row(3, 0, np.nan)),
        match=r"ref\.csv: times must be finite; knot 3",
    ),
    Case(
        "csv-empty",
        traj_csv(lambda t, x, u: ""),
        match=r"ref\.csv: empty CSV file; expected a header",
    ),
    Case(
        "csv-header-only",
        traj_csv(lambda t, x, u: HEADER + "\n"),
        match=r"ref\.csv: not a numeric table",
    ),
    Case(
        "csv-no-header",
        traj_csv(lambda t, x, u: csv_text(t, x, u, header=None)),
        match=r"ref\.csv: the first line must be the header t,q:",
    ),
    Case(
        "csv-header-without-t",
        traj_csv(lambda t, x, u: csv_text(t, x, u, header=HEADER.replace("t,", "time,", 1))),
        match=r"the first line must be the header",
    ),
    Case(
        "csv-header-out-of-order",
        traj_csv(
            lambda t, x, u: csv_text(
                t,
                x,
                u,
                header=HEADER.replace("q:q1,q:q2", "v:q1,q:q2").replace("v:q1,v:q2", "q:q1,v:q2"),
            )
        ),
        match=r"header columns must come as t, then q:",
    ),
    Case(
        "csv-short-rows",
        traj_csv(lambda t, x, u: csv_text(t, x[:, :7], u)),
        match=r"ref\.csv: the header has 11 columns, the rows have 10",
    ),
    Case(
        "csv-ragged-rows",
        traj_csv(lambda t, x, u: csv_text(t, x, u) + "1.0,2.0\n"),
        match=r"ref\.csv: not a numeric table",
    ),
    Case(
        "csv-text-cell",
        traj_csv(lambda t, x, u: csv_text(t, x, u).replace("0.001,", "soon,", 1)),
        match=r"ref\.csv: not a numeric table",
    ),
    Case(
        "csv-decreasing-time",
        traj_csv(with_row(20, 0, 0.0)),
        match=r"ref\.csv: knot times must be strictly increasing; knot 20",
    ),
    Case(
        "csv-repeated-time", traj_csv(with_row(21, 0, 0.020)), match=r"strictly increasing; knot 21"
    ),
    Case(
        "csv-late-start",
        traj_csv(lambda t, x, u: csv_text(t + 1e9, x, u)),
        match=r"knot times must lie within 1e\+06 s of zero",
    ),
    Case(
        "csv-one-row",
        traj_csv(lambda t, x, u: csv_text(t[:1], x[:1], u[:1])),
        match=r"expected at least 2 knot times",
    ),
    Case(
        "csv-fewer-states",
        traj_csv(
            lambda t, x, u: csv_text(
                t, x[:, :6], u, header=HEADER.replace(",q:q4", "").replace(",v:q4", "")
            )
        ),
        match=r"ref\.csv: expected 8 states per knot, got 6",
    ),
    Case(
        "csv-three-actions",
        traj_csv(
            lambda t, x, u: csv_text(t, x, np.column_stack([u, u[:, 0]]), header=HEADER + ",u:q9")
        ),
        match=r"expected 2 actions per knot, got 3",
    ),
    Case(
        "csv-far-off-manifold",
        traj_csv(_off_manifold(0.1)),
        match=r"ref\.csv: knot \d+ \(t = [\d.]+ s\) is off the state manifold by \|\|F\(x\)\|\| = ",
    ),
    Case(
        "csv-slightly-off-manifold-is-projected",
        traj_csv(_off_manifold(1e-5)),
        code=0,
        match=r"warning: .*ref\.csv: projected onto the state manifold \(largest residual",
        after=_html_written,
    ),
    Case("csv-valid", traj_csv(lambda t, x, u: csv_text(t, x, u)), code=0, after=_html_written),
    Case(
        "csv-fifo",
        special("fifo", "csv"),
        match=r"special\.csv: expected a regular file as trajectory file",
    ),
    Case("csv-dev-zero", special("zero", "csv"), match=r"special\.csv: expected a regular file"),
    Case(
        "csv-invalid-utf8",
        traj_bytes(b"t,\xff\n", "ref.csv"),
        match=r"ref\.csv: cannot read the trajectory file \(not UTF-8",
    ),
    Case("npz-valid", view_traj(_throw_npz), code=0, after=_html_written),
    Case(
        "npy-renamed-npz",
        view_traj(_npy_renamed),
        match=r"ref\.npz: not a trajectory file: a single \.npy array",
    ),
    Case(
        "npz-garbage",
        traj_bytes(b"PK\x03\x04 garbage that is not a zip"),
        match=r"ref\.npz: not a trajectory file \(an \.npz archive was expected\)",
    ),
    Case("npz-text", traj_bytes(b"hello"), match=r"ref\.npz: not a trajectory file"),
    Case("npz-empty", traj_bytes(b""), match=r"ref\.npz: not a trajectory file"),
    Case(
        "npz-missing-states",
        traj_npz(good_arrays(states=None)),
        match=r"ref\.npz: not a trajectory file: no states",
    ),
    Case(
        "npz-lying-header",
        view_traj(_lying_header),
        match=r"ref\.npz: trajectory file member 'states\.npy' declares 64000000000 bytes",
    ),
    Case(
        "npz-zip-bomb",
        view_traj(_zip_bomb),
        match=r"ref\.npz: trajectory file inflates to more than \d+ bytes",
    ),
    Case(
        "npz-object-array",
        view_traj(_object_array),
        match=r"ref\.npz: trajectory file member 'times\.npy' holds Python objects",
    ),
    Case(
        "npz-extra-member",
        view_traj(_extra_member),
        match=r"member 'evil\.py' is not a \.npy array",
    ),
    Case("npz-bad-meta", view_traj(_bad_meta), match=r"ref\.npz: not a trajectory file"),
    Case(
        "npz-nan-time",
        traj_npz(good_arrays(times=lambda t, x, u: np.where(np.arange(t.size) == 7, np.nan, t))),
        match=r"ref\.npz: times must be finite; knot 7",
    ),
    Case(
        "npz-inf-state",
        traj_npz(
            good_arrays(
                states=lambda t, x, u: np.where(np.arange(x.size).reshape(x.shape) == 17, np.inf, x)
            )
        ),
        match=r"ref\.npz: states must be finite; knot 2",
    ),
    Case(
        "npz-3d-states",
        traj_npz(good_arrays(states=lambda t, x, u: x.reshape(t.size, 2, 4))),
        match=r"expected 2-D states and actions",
    ),
    Case(
        "npz-string-times",
        traj_npz(good_arrays(times=lambda t, x, u: np.array(["soon"] * t.size))),
        match=r"ref\.npz: not a trajectory file \(could not convert",
    ),
    Case(
        "npz-wrong-actions",
        traj_npz(good_arrays(actions=lambda t, x, u: u[:, :1])),
        match=r"ref\.npz: expected 2 actions per knot, got 1",
    ),
    Case(
        "npz-length-mismatch",
        traj_npz(good_arrays(actions=lambda t, x, u: u[:-1])),
        match=r"300 times but 300 states and 299 actions",
    ),
    Case(
        "npz-folder",
        special("dir", "trajectory"),
        match=r"special\.npz: expected a trajectory file, got a folder",
    ),
    Case("npz-fifo", special("fifo", "trajectory"), match=r"special\.npz: expected a regular file"),
    Case(
        "npz-dev-zero",
        special("zero", "trajectory"),
        match=r"special\.npz: expected a regular file",
    ),
    Case(
        "trajectory-missing",
        cli("view", "ROBOT", "--trajectory", "TMP/none.npz", "--html", "TMP/v.html"),
        match=r"none\.npz: file not found",
    ),
    Case(
        "trajectory-txt",
        cli("view", "ROBOT", "--trajectory", "ROBOT", "--html", "TMP/v.html"),
        match=r"robot\.yaml: expected a \.npz or \.csv file",
    ),
]


def _record(tmp: Path, **changes) -> Path:
    t, x, u = throw(50)
    arrays = {
        "times": t,
        "states": x,
        "actions": u,
        "commanded": u,
        "forces": np.zeros((t.size, 3)),
        "residuals": np.zeros(t.size),
        "joint_names": np.array(["q1", "q2", "q5", "q4"]),
        "actuated_names": np.array(["q1", "q5"]),
        "meta": np.array(json.dumps({"events": [], "disturbances": [], "diverged_at": None})),
    }
    arrays.update(changes)
    path = tmp / "run.npz"
    with open(path, "wb") as f:
        np.savez(f, **{k: v for k, v in arrays.items() if v is not None})
    return path


def view_run(**changes) -> Callable[[Path], list[str]]:
    def build(tmp: Path) -> list[str]:
        yaml_path = robot(tmp)
        run = _record(tmp, **changes)
        return ["view", str(yaml_path), "--run", str(run), "--html", str(tmp / "v.html")]

    return build


RUN = [
    Case("run-valid", view_run(), code=0, after=_html_written),
    Case(
        "run-missing",
        cli("view", "ROBOT", "--run", "TMP/none.npz", "--html", "TMP/v.html"),
        match=r"none\.npz: file not found",
    ),
    Case(
        "run-garbage",
        lambda tmp: [
            *cli("view", "ROBOT", "--html", "TMP/v.html")(tmp),
            "--run",
            str(_write(tmp / "g.npz", b"\x00garbage")),
        ],
        match=r"g\.npz: not a simulation record \(an \.npz archive was expected\)",
    ),
    Case(
        "run-is-csv",
        lambda tmp: [
            *cli("view", "ROBOT", "--html", "TMP/v.html")(tmp),
            "--run",
            str(_write(tmp / "r.csv", csv_text(*throw(5)).encode())),
        ],
        match=r"r\.csv: not a simulation record",
    ),
    Case(
        "run-is-trajectory",
        lambda tmp: [
            *cli("view", "ROBOT", "--html", "TMP/v.html")(tmp),
            "--run",
            str(_throw_npz(tmp)),
        ],
        match=r"throw\.npz: not a simulation record \('commanded'\)",
    ),
    Case(
        "run-is-yaml",
        cli("view", "ROBOT", "--run", "ROBOT", "--html", "TMP/v.html"),
        match=r"robot\.yaml: not a simulation record",
    ),
    Case(
        "run-wrong-nx",
        view_run(states=np.zeros((50, 6))),
        match=r"run\.npz: not a simulation record \(6 states per sample, the robot has 8\)",
    ),
    Case(
        "run-nan-time",
        view_run(times=np.full(50, np.nan)),
        match=r"run\.npz: not a simulation record \(times not finite",
    ),
    Case(
        "run-short-forces",
        view_run(forces=np.zeros((3, 3))),
        match=r"run\.npz: not a simulation record \(arrays of inconsistent lengths\)",
    ),
    Case("run-bad-meta", view_run(meta=np.array("[]")), match=r"run\.npz: not a simulation record"),
    Case(
        "run-fifo",
        special("fifo", "run"),
        match=r"special\.npz: expected a regular file as simulation record",
    ),
    Case("run-dev-zero", special("zero", "run"), match=r"special\.npz: expected a regular file"),
    Case(
        "run-folder",
        special("dir", "run"),
        match=r"special\.npz: expected a simulation record, got a folder",
    ),
]


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def stab(*extra: str) -> Callable[[Path], list[str]]:
    return cli("stabilize", "ROBOT", "--out", "TMP/out", "--json", *extra)


def option(command: str, flag: str, value: str) -> Case:
    """A refused option value: exit 2 naming the option, before any work."""
    base = {
        "stabilize": ["stabilize", "ROBOT", "--out", "TMP/out"],
        "track": ["track", "ROBOT", "--out", "TMP/out"],
        "plan": ["plan", "ROBOT", "--out", "TMP/p.npz"],
        "view": ["view", "ROBOT", "--html", "TMP/v.html"],
        "singularities": ["singularities", "ROBOT"],
    }[command]
    return Case(
        f"{command}{flag}={value[:12]}",
        cli(*base, flag, value),
        match=rf"parallel-lqr {command}: error: argument {flag}: expected .*\(see --help\)$",
    )


NUMBERS = (
    [option("stabilize", "--duration", v) for v in ("inf", "nan", "-1", "0", "1e9", "abc", "-inf")]
    + [option("stabilize", "--rate", v) for v in ("0", "0.001", "-5", "inf", "nan", "1e12")]
    + [option("stabilize", "--noise", v) for v in ("nan", "-1", "inf", "5")]
    + [option("stabilize", "--delay", v) for v in ("-5", "1.5", "abc", "10000000")]
    + [option("stabilize", "--seed", v) for v in ("-1", "1.5", BIG, "nan")]
    + [option("stabilize", "--trials", v) for v in ("0", "-1", "1.5", "inf")]
    + [option("stabilize", "--mass-scale", v) for v in ("nan", "0", "-1", "inf", "1e9")]
    + [option("stabilize", "--length-scale", v) for v in ("0", "nan", "-2")]
    + [option("stabilize", "--disturbance-max", v) for v in ("nan", "inf", "-15")]
    + [
        option("track", "--rate", "0"),
        option("track", "--disturbance-max", "nan"),
        option("track", "--trials", "0"),
        option("track", "--seed", "-1"),
        option("plan", "--seed", "-1"),
        option("plan", "--end-effector", "nan"),
        option("plan", "--end-effector", "1e9"),
        option("view", "--exit-after", "nan"),
        option("view", "--exit-after", "-1"),
        Case(
            "steps-beyond-the-cap",
            cli(
                "stabilize", "ROBOT", "--duration", "10000", "--rate", "100000", "--out", "TMP/out"
            ),
            match=r"10000 s at 100000 Hz is 1000000000 control steps, more than 10000000",
        ),
        option("stabilize", "--armature", "inf"),
        option("stabilize", "--joint-friction", "nan"),
        option("stabilize", "--joint-damping", "-1"),
        option("stabilize", "--actuator-delay", "-5"),
        option("stabilize", "--solimp-d", "1"),
        option("singularities", "--samples", "0"),
        option("singularities", "--max-poses", "-1"),
        option("singularities", "--seed", "nan"),
        Case(
            "unknown-option",
            cli("stabilize", "ROBOT", "--speed", "3"),
            match=r"parallel-lqr: error: unrecognized arguments: --speed 3",
        ),
        Case(
            "bad-choice",
            cli("stabilize", "ROBOT", "--controller", "pid"),
            match=r"argument --controller: invalid choice: 'pid'",
        ),
        Case("no-command", lambda tmp: [], match=r"^$"),
        Case("stabilize-short-run", stab("--duration", "0.05"), code=0, after=strict_json),
        Case(
            "stabilize-with-noise-and-delay",
            stab("--duration", "0.05", "--noise", "1e-3", "--delay", "2", "--rate", "500"),
            code=0,
            after=strict_json,
        ),
    ]
)


def _same_as(target: str, link: str) -> Callable[[Path], None]:
    def plant(tmp: Path) -> None:
        (tmp / "out").mkdir(exist_ok=True)
        (tmp / "out" / link).symlink_to(tmp / target)

    return plant


def with_setup(setup: Callable[[Path], None], build: Callable[[Path], list[str]]):
    def run(tmp: Path) -> list[str]:
        argv = build(tmp)
        setup(tmp)
        return argv

    return run


def _outside_intact(tmp: Path, _: str) -> None:
    assert (tmp / "outside.txt").read_text() == "keep me"
    link = tmp / "out" / "hold_lqr.npz"
    assert link.is_file() and not link.is_symlink()
    unchanged("robot.yaml", "five_bar.urdf")(tmp, _)


def _ct_elsewhere(tmp: Path, _: str) -> None:
    assert (tmp / "a_ct.html").read_text() == "mine"
    assert (tmp / "a.html").read_text().startswith("<!DOCTYPE html>")
    assert (tmp / "out" / "track_ct.html").is_file()


def _short_reference(tmp: Path) -> None:
    (tmp / "ref.csv").write_text(csv_text(*throw(200)))
    (tmp / "a_ct.html").write_text("mine")


OUTPUTS = [
    Case(
        "html-over-robot-yaml",
        cli("stabilize", "ROBOT", "--html", "ROBOT", "--duration", "0.05", "--out", "TMP/out"),
        match=r"robot\.yaml: refusing to write the animation \(--html\) over an input of this command",
        after=unchanged("robot.yaml"),
    ),
    Case(
        "html-over-urdf",
        cli("stabilize", "ROBOT", "--html", "URDF", "--duration", "0.05", "--out", "TMP/out"),
        match=r"five_bar\.urdf: refusing to write .* over an input",
        after=unchanged("five_bar.urdf"),
    ),
    Case(
        "track-html-over-trajectory",
        with_setup(
            _short_reference,
            cli(
                "track",
                "ROBOT",
                "--trajectory",
                "TMP/ref.csv",
                "--html",
                "TMP/ref.csv",
                "--out",
                "TMP/out",
            ),
        ),
        match=r"ref\.csv: refusing to write the animation \(--html\) over an input",
        after=unchanged("ref.csv"),
    ),
    Case(
        "view-html-over-robot",
        cli("view", "ROBOT", "--html", "ROBOT"),
        match=r"robot\.yaml: refusing to write the page \(--html\) over an input",
        after=unchanged("robot.yaml"),
    ),
    Case(
        "view-html-over-urdf",
        cli("view", "ROBOT", "--html", "URDF"),
        match=r"five_bar\.urdf: refusing to write",
        after=unchanged("five_bar.urdf"),
    ),
    Case(
        "view-html-over-trajectory",
        with_setup(
            _short_reference,
            cli("view", "ROBOT", "--trajectory", "TMP/ref.csv", "--html", "TMP/ref.csv"),
        ),
        match=r"ref\.csv: refusing to write",
        after=unchanged("ref.csv"),
    ),
    Case(
        "view-html-through-symlink-to-robot",
        with_setup(
            lambda tmp: (tmp / "link.html").symlink_to(tmp / "robot.yaml"),
            cli("view", "ROBOT", "--html", "TMP/link.html"),
        ),
        match=r"link\.html: refusing to write",
        after=unchanged("robot.yaml"),
    ),
    Case(
        "view-html-missing-folder",
        cli("view", "ROBOT", "--html", "TMP/nowhere/v.html"),
        match=r"v\.html: cannot write the page \(--html\): folder .*nowhere does not exist",
    ),
    Case(
        "view-html-is-folder",
        cli("view", "ROBOT", "--html", "TMP"),
        match=r"cannot write the page \(--html\): it is a folder",
    ),
    Case(
        "out-is-a-file",
        cli("stabilize", "ROBOT", "--out", "ROBOT"),
        match=r"robot\.yaml: --out names an existing file; expected a folder",
        after=unchanged("robot.yaml"),
    ),
    Case(
        "demo-out-is-a-file",
        cli("demo", "--out", "ROBOT"),
        match=r"robot\.yaml: --out names an existing file",
        after=unchanged("robot.yaml"),
    ),
    Case(
        "out-below-a-file",
        cli("stabilize", "ROBOT", "--out", "TMP/robot.yaml/sub"),
        match=r"robot\.yaml/sub: cannot create the output folder",
    ),
    Case(
        "track-out-is-a-file",
        with_setup(
            _short_reference,
            cli("track", "ROBOT", "--trajectory", "TMP/ref.csv", "--out", "TMP/ref.csv"),
        ),
        match=r"ref\.csv: --out names an existing file",
        after=unchanged("ref.csv"),
    ),
    Case(
        "sweep-out-of-range",
        cli("stabilize", "ROBOT", "--trials", "2", "--sweep", "noise=-1:1:3", "--out", "TMP/out"),
        match=r"--sweep noise: expected a number in \[0, 1\] rad, got '-1.0'",
    ),
    Case(
        "sweep-too-many-values",
        cli("stabilize", "ROBOT", "--trials", "2", "--sweep", "mass-scale=1:2:100000000"),
        match=r"N must be a whole number >= 1 and <= 1000, got '100000000'",
    ),
    Case(
        "campaign-too-large",
        cli(
            "stabilize",
            "ROBOT",
            "--trials",
            "1000",
            "--sweep",
            "mass-scale=1:2:1000",
            "--sweep",
            "noise=0:0.1:1000",
            "--out",
            "TMP/out",
        ),
        match=r"the campaign would run 1000000000 trials",
    ),
    Case(
        "plan-out-nonexistent-folder",
        cli("plan", "ROBOT", "--out", "/nonexistent/x.npz"),
        match=r"/nonexistent/x\.npz: cannot write the trajectory \(--out\): folder /nonexistent does not exist",
    ),
    Case(
        "plan-out-txt",
        cli("plan", "ROBOT", "--out", "TMP/plan.txt"),
        match=r"--out '.*plan\.txt': expected a \.npz or \.csv file name",
    ),
    Case(
        "plan-out-is-folder",
        with_setup(lambda tmp: (tmp / "p.npz").mkdir(), cli("plan", "ROBOT", "--out", "TMP/p.npz")),
        match=r"p\.npz: cannot write the trajectory \(--out\): it is a folder",
    ),
    Case(
        "symlink-planted-in-out",
        with_setup(
            lambda tmp: (
                (tmp / "outside.txt").write_text("keep me"),
                _same_as("outside.txt", "hold_lqr.npz")(tmp),
            ),
            stab("--duration", "0.05"),
        ),
        code=0,
        after=_outside_intact,
    ),
    Case(
        "symlink-in-out-to-robot",
        with_setup(_same_as("robot.yaml", "hold_lqr.csv"), stab("--duration", "0.05")),
        match=r"hold_lqr\.csv: refusing to write the record over an input of this command",
        after=unchanged("robot.yaml"),
    ),
    Case(
        "stabilize-html-written",
        cli(
            "stabilize",
            "ROBOT",
            "--duration",
            "0.05",
            "--out",
            "TMP/out",
            "--html",
            "TMP/a.html",
            "--json",
        ),
        code=0,
        after=lambda tmp, out: (strict_json(tmp, out), _html_exists(tmp / "a.html")),
    ),
    Case(
        "track-ct-animation-has-its-own-name",
        with_setup(
            _short_reference,
            cli(
                "track",
                "ROBOT",
                "--trajectory",
                "TMP/ref.csv",
                "--html",
                "TMP/a.html",
                "--out",
                "TMP/out",
                "--json",
            ),
        ),
        code=0,
        after=_ct_elsewhere,
    ),
]


def _html_exists(path: Path) -> None:
    assert path.read_text().startswith("<!DOCTYPE html>")


CASES = DESCRIPTION + URDF_CASES + TRAJECTORY + RUN + NUMBERS + OUTPUTS


def test_the_suite_has_at_least_150_cases_over_every_class():
    assert len(CASES) >= 150
    assert all(
        len(group) >= 10 for group in (DESCRIPTION, URDF_CASES, TRAJECTORY, RUN, NUMBERS, OUTPUTS)
    )
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.fixture
def alarm():
    """Fail a case that runs longer than TIMEOUT seconds (a hang)."""

    def ring(*_):
        raise Hang(f"no answer within {TIMEOUT} s")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.alarm(TIMEOUT)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_gets_its_stated_outcome(case, tmp_path, capfd, alarm, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = case.build(tmp_path)
    code = main(argv)
    out, err = capfd.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    assert code == case.code, f"exit {code}, stderr: {err[:500]}"
    if case.code == 2 and argv:
        lines = err.strip().splitlines()
        assert len(lines) == 1, f"expected one line, got {err[:1000]!r}"
        assert len(lines[0]) <= 300, lines[0]
        assert re.search(case.match, lines[0]), lines[0]
    elif case.match:
        assert re.search(case.match, err), err
    if case.after is not None:
        case.after(tmp_path, out)


# ------------------------------------------------------------ real subprocesses
SUBPROCESS = [
    ("dev-zero", lambda tmp: ["check", "/dev/zero"], r"/dev/zero: expected a regular file"),
    ("fifo", special("fifo", "robot"), r"special\.yaml: expected a regular file"),
    (
        "duration-inf",
        cli("stabilize", "ROBOT", "--duration", "inf"),
        r"argument --duration: expected a finite number",
    ),
    ("k_u-inf", yaml_append("weights: {k_u: .inf}\n"), r"weights\.k_u': expected a finite number"),
    (
        "nested-brackets",
        yaml_raw("name: " + "[" * NEST + "]" * NEST + "\n"),
        r"nesting deeper than",
    ),
    ("html-over-robot", cli("stabilize", "ROBOT", "--html", "ROBOT"), r"refusing to write"),
    ("urdf-noise", urdf_sub(r"<limit[^>]*/>", ""), r"does not specify limits"),
    (
        "run-garbage",
        lambda tmp: [*cli("view", "ROBOT")(tmp), "--run", str(_write(tmp / "g.npz", b"junk"))],
        r"g\.npz: not a simulation record",
    ),
]


@pytest.mark.parametrize("name,build,match", SUBPROCESS, ids=[s[0] for s in SUBPROCESS])
def test_a_real_process_exits_2_with_one_line_and_no_traceback(name, build, match, tmp_path):
    argv = build(tmp_path)
    yaml_path = tmp_path / "robot.yaml"
    before = yaml_path.read_bytes() if yaml_path.is_file() else None
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "parallel_lqr", *argv],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env=env,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(match, lines[0]), proc.stderr[:2000]
    if before is not None:
        assert yaml_path.read_bytes() == before
