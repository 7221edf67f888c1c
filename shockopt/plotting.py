"""Plots (matplotlib, Agg backend, PNG): engineering units in every label."""

from __future__ import annotations

import contextlib
import warnings
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

MS, MN, MM, MPA = 1e3, 1e-6, 1e3, 1e-6


#: margins of a column of panels, inches: left (the y tick labels and label), right,
#: bottom and top (the title), and between two panels (the upper one's x labels).  Set,
#: not measured: matplotlib's tight layout lays out every tick to find them, a third of
#: the time of such a figure (0.15 of 0.45 s for three panels)
PANEL_MARGINS = (0.85, 0.2, 0.6, 0.35, 0.7)


@contextlib.contextmanager
def figure(path: Path, *args, dpi: int = 120, margins: tuple | None = None, **kwargs):
    """``subplots(*args, **kwargs)`` of a new figure, saved as PNG at the end of the
    block.  The figure is drawn by the Agg canvas alone, without pyplot (0.4 s of
    imports, and no global figure registry to leak into on an error).  ``margins``
    (:data:`PANEL_MARGINS`) for a column of panels, ``()`` when the block sets its own;
    else matplotlib's tight layout."""
    subplot_args = {k: kwargs.pop(k) for k in ("squeeze", "sharex") if k in kwargs}
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    axes = fig.subplots(*args, **subplot_args)
    with warnings.catch_warnings():
        # titles carry the user's names: a character the font lacks is drawn as a box
        warnings.filterwarnings("ignore", message=r"Glyph \d+ .* missing from font")
        yield fig, axes
        if margins is None:
            fig.tight_layout()
        elif margins:  # () : the caller set them
            _set_margins(fig, margins)
        # zlib level 1: a third of the encoding time, files about 10 % larger
        fig.savefig(path, dpi=dpi, pil_kwargs={"compress_level": 1})


def _set_margins(fig, margins) -> None:
    left, right, bottom, top, between = margins
    w, h = fig.get_size_inches()
    rows = fig.axes[0].get_subplotspec().get_gridspec().nrows if fig.axes else 1
    height = (h - bottom - top - between * (rows - 1)) / rows  # of one panel
    fig.subplots_adjust(
        left=left / w,
        right=1 - right / w,
        bottom=bottom / h,
        top=1 - top / h,
        hspace=between / height,
    )


def _target_line(ax, curve, t_max):
    """The target dashed, and its corridor (when it has one) shaded behind it."""
    t_max = max(t_max, curve.duration)
    t = np.linspace(0, t_max, 2000)
    if curve.corridor is not None:
        tc = curve.corridor_bounds[0]
        tt = np.append(tc[tc < t_max], t_max)
        lo, hi = curve.corridor_at(tt)
        ax.fill_between(
            tt * MS,
            np.maximum(lo, 0) * MN,
            hi * MN,
            color="0.85",
            lw=0,
            label=f"corridor ({curve.corridor.describe()})",
        )
    ax.plot(t * MS, curve.force(t) * MN, "k--", lw=1.5, label="target", zorder=5)  # on top


def force_plot(path: Path, curve, lines: list[tuple[str, np.ndarray, np.ndarray]], title: str):
    """Muzzle force against time: each line (label, t [s], F [N][, style]) and the target
    dashed (with its corridor shaded)."""
    with figure(path, figsize=(7, 4.2), margins=PANEL_MARGINS) as (_, ax):
        if curve is not None:
            _target_line(ax, curve, max([float(ln[1][-1]) for ln in lines] + [curve.duration]))
        for label, t, F, *style in lines:  # (label, t, F[, matplotlib line style])
            ax.plot(t * MS, F * MN, *style, lw=2.0 if style else 1.4, label=label)
        ax.set_xlabel("Time [ms]")
        ax.set_ylabel("Muzzle force F_n [MN]")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)


def panels_plot(path: Path, panels: list[dict], title: str):
    """Stacked panels; each dict: ylabel, xlabel, lines [(label, x, y, style)]."""
    size = (7, 2.6 * len(panels))
    with figure(
        path, len(panels), 1, figsize=size, squeeze=False, dpi=110, margins=PANEL_MARGINS
    ) as (_, axes):
        for ax, panel in zip(axes[:, 0], panels, strict=True):
            for label, x, y, style in panel["lines"]:
                ax.plot(x, y, style, lw=1.3, label=label)
            ax.set_xlabel(panel["xlabel"])
            ax.set_ylabel(panel["ylabel"])
            ax.grid(alpha=0.3)
            if len(panel["lines"]) > 1 or panel.get("legend"):
                ax.legend(fontsize=8)
        axes[0, 0].set_title(title)
