"""The machine and the software the benchmark figures were measured with."""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import scipy

from parallel_lqr.native import native_status

__all__ = ["machine_info"]


def machine_info() -> dict[str, Any]:
    """The machine and the software versions the figures were measured with."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    usable: int | None
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    blas = None
    try:
        info = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        blas = f"{info.get('name')} {info.get('version')}"
    except Exception:  # numpy < 2 or a build without the record
        pass
    libraries = None
    try:
        import threadpoolctl

        libraries = [
            {
                key: lib.get(key)
                for key in ("internal_api", "version", "architecture", "num_threads")
            }
            for lib in threadpoolctl.threadpool_info()
        ]
    except ImportError:
        pass
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pin.__version__,
        "blas": blas,
        "blas_libraries": libraries,
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
        "openblas_l2_size": os.environ.get("OPENBLAS_L2_SIZE"),
        "load_average": load,
        # g and the plant step in C++ (parallel_lqr.native), or the Python path and why
        "native_core": native_status(),
    }
