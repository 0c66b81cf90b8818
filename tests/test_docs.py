"""The documentation builds with warnings as errors (mkdocs --strict), and its generated parts."""

from __future__ import annotations

import subprocess
import sys

import pytest

import parallel_lqr

from .conftest import ROOT


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("docs") / "site"
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return out


def test_docs_build_strict(site):
    assert (site / "index.html").is_file()
    assert (site / "guide-new-robot" / "index.html").is_file()


def test_architecture_page_lists_every_module_of_the_package(site):
    """The layer picture and the module table are made from the code by a docs hook."""
    page = (site / "architecture" / "index.html").read_text()
    package = ROOT / "parallel_lqr"
    for path in package.rglob("*.py"):
        parts = path.relative_to(package).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "__init__" else parts
        if parts:
            assert f"parallel_lqr.{'.'.join(parts)}" in page, parts
    assert "imports flow downward only" in page and "12 interface" in page
    assert parallel_lqr.__doc__ and "Layers" in parallel_lqr.__doc__
