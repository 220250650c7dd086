"""Reductions over a stream of scored chunks (a grid too large to score at once): what the flat
readout and the nearest-grid-point search share, below both the grids and their Wigner matrices."""

from __future__ import annotations

import torch

__all__ = ["running_argmax"]


def running_argmax(scored_chunks) -> tuple[torch.Tensor, torch.Tensor]:
    """Max and argmax over a stream of ``(start, scores)`` chunks, scores of shape (B, c).

    Returns
    -------
    value : (B,) and index : (B,) long, the index counted from the start of the stream.
    """
    best = best_idx = None
    for start, scores in scored_chunks:
        value, idx = scores.max(dim=1)
        if best is None:
            best, best_idx = value, idx + start
            continue
        better = value > best
        best = torch.where(better, value, best)
        best_idx = torch.where(better, idx + start, best_idx)
    return best, best_idx
