"""matplotlib without a display, and atomic PNG writes, for every report's figures."""

from __future__ import annotations

from insertctl.atomic import write_atomic


def plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot

    return pyplot


def save(fig, path) -> None:
    fig.tight_layout()
    write_atomic(path, lambda p: fig.savefig(p, format="png"))
    plt().close(fig)
