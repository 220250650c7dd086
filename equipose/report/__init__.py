"""``python -m equipose.report <multirun dir> [--table NAME]`` — aggregate a sweep into the
paper's table layout (markdown and CSV), mean ± std over seeds, with the paper's numbers as
reference rows where the sweep matches a paper table."""

from .aggregate import aggregate, format_markdown, load_jobs

__all__ = ["aggregate", "format_markdown", "load_jobs"]
