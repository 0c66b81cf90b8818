"""One writer for the package's time-series records (runs and trajectories).

A record is written as ``.npz`` (every array, the names, and JSON metadata)
or as ``.csv`` (one row per sample, a header of labels), chosen by the file
suffix.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np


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
        np.savez_compressed(path, **arrays, meta=np.array(json_dumps(meta)))
    elif path.suffix == ".csv":
        header, rows = table()
        np.savetxt(path, rows, delimiter=",", header=",".join(header), comments="")
    else:
        raise error(f"{path}: expected a .npz or .csv file name")
    return path


def names_array(names: tuple[str, ...]) -> np.ndarray:
    """Names as a string array (``np.load`` without pickles reads them back)."""
    return np.array(names, dtype=str)


def json_dumps(meta: Mapping[str, Any]) -> str:
    """JSON text of ``meta``; numpy values become lists or numbers, others their ``str``."""
    return json.dumps(meta, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))


def json_loads(text: str) -> dict[str, Any]:
    """The metadata written by :func:`json_dumps` (empty text: no metadata)."""
    return json.loads(text) if text else {}
