"""How a report writes its numbers and paths — one place for every precision.

- the tables (``<table>.md``, :func:`table_number`): accuracies to 4 decimals, angles in degrees
  to 2, other figures (log-likelihoods) to 2, each ``mean ± std``;
- ``results/README.md`` (:func:`readme_number`): angles (medians) to 0.1°, accuracies to 0.001,
  log-likelihoods to 0.01, minus signs as "−";
- the paper's figures (:func:`paper_number`): its own decimals, accuracies at least 3;
- paths (:func:`shown_path`): relative to the working directory, or the folder's name.
"""

from __future__ import annotations

import math
import os

__all__ = ["table_number", "readme_number", "paper_number", "readme_digits", "readme_unit", "minus", "shown_path"]


def table_number(key: str, value: float, std: float | None = None) -> str:
    """A cell of a table by its metrics.json key: accuracies (``acc*``) to 4 decimals, angles
    (``*deg``) in degrees to 2, other figures to 2; "n/a" for a missing or NaN value."""
    if value is None or math.isnan(value):
        return "n/a"
    if key.endswith("deg"):
        return f"{value:.2f}°" + ("" if std is None else f" ± {std:.2f}")
    digits = 4 if key.split("/")[-1].startswith("acc") else 2
    return f"{value:.{digits}f}" + ("" if std is None else f" ± {std:.{digits}f}")


def minus(x):
    """``-`` as the typographic minus "−" (strings only)."""
    return x.replace("-", "−") if isinstance(x, str) else x


def readme_digits(header: str) -> int:
    """Angles (medians) to 0.1°, accuracies to 0.001, log-likelihoods to 0.01."""
    return 1 if "median" in header else 3 if header.startswith(("Acc", "asymmetric Acc")) else 2


def readme_unit(header: str) -> str:
    return "°" if "median" in header else ""


def readme_number(header: str, value: float, std: float | None = None, digits: int | None = None, signed: bool = False) -> str:
    """A figure of the README by its column header (:func:`readme_digits`), ``± std`` where
    given; minus signs as "−"; "n/a" for NaN."""
    if value is None or math.isnan(value):
        return "n/a"
    d = readme_digits(header) if digits is None else digits
    text = f"{value:+.{d}f}" if signed else f"{value:.{d}f}"
    if std is not None and not math.isnan(std):
        text += f" ± {std:.{d}f}"
    return minus(text + readme_unit(header))


def paper_number(v: float, header: str, digits: int | None = None) -> str:
    """A paper figure as the paper prints it: its own decimals (accuracies at least 3)."""
    if digits is not None:
        return f"{v:.{digits}f}"
    text = f"{v:.4f}".rstrip("0").rstrip(".")
    if header.startswith(("Acc", "asymmetric Acc")):
        decimals = len(text.partition(".")[2])
        text = f"{v:.{max(3, decimals)}f}"
    return text


def shown_path(path: str) -> str:
    """A path as a report states it: relative to the working directory, or its name where it
    lies outside."""
    rel = os.path.relpath(path)
    return rel if not rel.startswith("..") else os.path.basename(os.path.normpath(path))
