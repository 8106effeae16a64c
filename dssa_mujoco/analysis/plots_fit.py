"""The plot of ``dssa fit``: the data against the fitted model.

Drawing only; the fit is ``damper.fit``'s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plots import color, pyplot, save_figure


def fit_plot(vel_mps: np.ndarray, force_N: np.ndarray, predicted_N: np.ndarray, *,
             mode: str, label: str, curve_markers: bool, path: Path, title: str) -> Path:
    """Measured force (N, tension positive) against stroke velocity (m/s,
    extension positive) as points, the fitted model's force at the same
    velocities as a line (sorted by velocity); ``curve_markers`` marks the
    model at each point (a characteristic's few points)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.8), layout='constrained')
    ax.scatter(vel_mps, force_N, s=4 if len(vel_mps) > 50 else 20, color='0.4', alpha=0.6,
               label='data')
    order = np.argsort(vel_mps)
    ax.plot(vel_mps[order], predicted_N[order], color=color(mode), lw=1.2,
            marker='.' if curve_markers else None, label=label)
    ax.set_xlabel('stroke velocity (m/s), + extension')
    ax.set_ylabel('damper force (N), + tension')
    ax.legend()
    ax.set_title(title)
    return save_figure(fig, path)
