"""Helpers shared by the plot modules."""

from __future__ import annotations

from pathlib import Path

from ..errors import ParameterError

#: File suffixes a figure can be written to.
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def check_figure_path(path) -> Path:
    """``path`` as a Path after checking its suffix names a figure format (PNG, SVG, PDF)."""
    path = Path(path)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise ParameterError(f"figure file must end in .png, .svg or .pdf, got {str(path)!r}")
    return path


def save_figure(fig, path) -> Path:
    """Write ``fig`` to ``path`` as PNG, SVG or PDF, chosen by the suffix."""
    path = check_figure_path(path)
    fig.savefig(path, format=path.suffix[1:].lower(), dpi=150, bbox_inches="tight")
    return path
