"""The documentation builds with warnings as errors (mkdocs --strict)."""

from __future__ import annotations

import subprocess
import sys

from .conftest import ROOT


def test_docs_build_strict(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "site" / "index.html").is_file()
    assert (tmp_path / "site" / "guide-new-robot" / "index.html").is_file()
