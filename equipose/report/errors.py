"""The report's one error type: bad input said in one line (the file, key or option, and the fix)."""

from __future__ import annotations

__all__ = ["ReportError"]


class ReportError(ValueError):
    """Input the report cannot use; ``python -m equipose.report`` prints its message as one line
    (no traceback) and exits with status 2."""
