"""Helpers shared by the gallery's scenes."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..io import save_figure  # noqa: E402

RHO = 2650.0   # kg/m3: quartz grains
G = 9.81


def figure(*args, **kw):
    return plt.subplots(*args, **kw)


def save(fig, path):
    fig.tight_layout()
    save_figure(fig, path, 110)
    plt.close(fig)
