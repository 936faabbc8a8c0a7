"""Tactile figures: the two pads' images for several in-hand offsets, beside the peg's pose."""

from __future__ import annotations

import math
from pathlib import Path

from insertctl.atomic import write_atomic


def sensor_images_figure(rows, path: Path) -> None:
    """rows: (view of pad 0, image of pad 0, image of pad 1) per grasp; one row of the figure
    each, titled with the peg's pose as pad 0 sees it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(rows), 2, figsize=(5.6, 2.1 * len(rows)), dpi=120, squeeze=False)
    for (view, left, right), (a, b) in zip(rows, axes, strict=True):
        a.imshow(left)
        b.imshow(right)
        pose = f"dx {view.u_mm:+.1f} mm, dz {view.v_mm:+.1f} mm, dθ {math.degrees(view.theta_rad):+.0f}°"
        a.set_title(f"pad 0 · {pose}", fontsize=7)
        b.set_title("pad 1", fontsize=7)
        for ax in (a, b):
            ax.set_xticks([])
            ax.set_yticks([])
    fig.tight_layout()
    write_atomic(path, lambda p: fig.savefig(p, format="png"))
    plt.close(fig)
