"""Types of command-line arguments: numbers checked as they enter.

Each function is an ``argparse`` ``type=``: it turns the text into a value or
raises ``argparse.ArgumentTypeError`` with a message saying what was expected,
so ``--duration inf``, ``--rate 0``, ``--noise nan`` or ``--delay -5`` stop
before any work, with exit status 2 and one line naming the option.

The bounds are generous sanity limits, not physics: they keep a typo from
turning into hours of simulation or gigabytes of memory.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from parallel_lqr.files import short

MAX_DURATION = 1e4
"""Longest run accepted from the command line [s]."""

MIN_RATE, MAX_RATE = 1.0, 1e6
"""Controller rates accepted from the command line [Hz]."""

MAX_FORCE = 1e6
"""Largest push magnitude accepted [N]."""

MAX_SCALE = 1e3
"""Largest model-error scale factor (and smallest is its inverse)."""

MAX_COUNT = 10**6
"""Largest number of trials or delay periods."""

MAX_SEED = 2**63 - 1


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {short(text)}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {short(text)}")
    return value


def _integer(text: str) -> int:
    try:
        return int(text.strip(), 10) if len(text) < 40 else int("x")
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {short(text)}") from None


def bounded(
    low: float,
    high: float,
    *,
    open_low: bool = False,
    open_high: bool = False,
    unit: str = "",
) -> Callable[[str], float]:
    """A finite number in [low, high] (ends left out with ``open_low``, ``open_high``)."""
    unit_text = f" {unit}" if unit else ""
    lo, hi = "(" if open_low else "[", ")" if open_high else "]"

    def parse(text: str) -> float:
        value = _number(text)
        if (
            value < low
            or (open_low and value == low)
            or value > high
            or (open_high and value == high)
        ):
            raise argparse.ArgumentTypeError(
                f"expected a number in {lo}{low:g}, {high:g}{hi}{unit_text}, got {short(text)}"
            )
        return value

    parse.__name__ = "number"
    return parse


def count(low: int, high: int = MAX_COUNT) -> Callable[[str], int]:
    """An integer in [low, high]."""

    def parse(text: str) -> int:
        value = _integer(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"expected an integer from {low} to {high}, got {short(text)}"
            )
        return value

    parse.__name__ = "integer"
    return parse


duration = bounded(0.0, MAX_DURATION, open_low=True, unit="s")
rate = bounded(MIN_RATE, MAX_RATE, unit="Hz")
force = bounded(0.0, MAX_FORCE, unit="N")
scale = bounded(1.0 / MAX_SCALE, MAX_SCALE)
noise = bounded(0.0, 1.0, unit="rad")
seconds = bounded(0.0, 1e6, unit="s")
physical = bounded(0.0, 1e6)
impedance = bounded(0.0, 1.0, open_low=True, open_high=True)
seed = count(0, MAX_SEED)
trials = count(1)
delay = count(0)
