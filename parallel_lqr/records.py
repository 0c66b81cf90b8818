"""One writer for the package's time-series records (runs and trajectories).

A record is written as ``.npz`` (every array, the names, and JSON metadata)
or as ``.csv`` (one row per sample, a header of labels), chosen by the file
suffix, through :func:`parallel_lqr.files.write_file` (a temporary file, then
``os.replace``).
"""

from __future__ import annotations

import io
import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.files import write_file


def write_record(
    path: str | Path,
    arrays: Mapping[str, np.ndarray],
    meta: Mapping[str, Any],
    table: Callable[[], tuple[list[str], np.ndarray]],
    *,
    error: type[Exception] = ValueError,
) -> Path:
    """Write a record to ``path`` (``.npz`` or ``.csv``) and return the path.

    Parameters
    ----------
    path:
        The file; its suffix picks the format.
    arrays:
        The ``.npz`` arrays, by name (names as string arrays).
    meta:
        JSON-ready metadata, stored in the ``.npz`` as ``meta``.
    table:
        Returns the CSV header labels and the (N, columns) table; called for
        ``.csv`` only.
    error:
        Exception class raised for another suffix.
    """
    path = Path(path)
    if path.suffix == ".npz":
        everything = {**arrays, "meta": np.array(json_dumps(meta))}
        return write_file(path, lambda f: np.savez_compressed(f, **everything), "record")
    if path.suffix == ".csv":
        header, rows = table()
        text = io.StringIO()
        np.savetxt(text, rows, delimiter=",", header=",".join(header), comments="")
        return write_file(path, text.getvalue(), "record")
    raise error(f"{path}: expected a .npz or .csv file name")


def names_array(names: tuple[str, ...]) -> np.ndarray:
    """Names as a string array (``np.load`` without pickles reads them back)."""
    return np.array(names, dtype=str)


def json_dumps(meta: Mapping[str, Any]) -> str:
    """JSON text of ``meta``; numpy values become lists or numbers, others their ``str``."""
    return json.dumps(meta, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))


def json_loads(text: str) -> dict[str, Any]:
    """The metadata written by :func:`json_dumps` (empty text: no metadata)."""
    return json.loads(text) if text else {}
