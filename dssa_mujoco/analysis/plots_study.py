"""Figures of a design study: the front, and the chosen damper's characteristic."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plots import pyplot, save_figure, color


def pareto_plot(path: Path, *, names: tuple[str, ...], goals: tuple[str, ...],
                points: np.ndarray, feasible: np.ndarray, on_front: np.ndarray,
                start: np.ndarray | None = None, chosen: np.ndarray | None = None,
                fixed_line: np.ndarray | None = None, title: str = '') -> Path:
    """Two objectives: every trial (dominated grey, infeasible crossed), the
    front joined in order, the starting and chosen designs, and the line of
    fixed dampers between soft and hard where it is known.  One objective:
    the objective of each trial in the order they ran."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    p = np.asarray(points, dtype=float)
    if p.shape[1] >= 2:
        x, y = p[:, 0], p[:, 1]
        ax.scatter(x[feasible & ~on_front], y[feasible & ~on_front], s=14, c='#b0b0b0',
                   label='dominated trials')
        ax.scatter(x[~feasible], y[~feasible], s=18, marker='x', c='#d62728', alpha=0.6,
                   label='infeasible trials')
        order = np.argsort(x[on_front])
        ax.plot(x[on_front][order], y[on_front][order], '-o', ms=5, c=color('dssa'),
                label='Pareto front')
        if fixed_line is not None and len(fixed_line):
            ax.plot(fixed_line[:, 0], fixed_line[:, 1], '--s', ms=4, c=color('passive'),
                    label='fixed dampers, soft to hard')
        if start is not None:
            ax.scatter(*start[:2], s=90, marker='*', c='k', zorder=5, label='starting design')
        if chosen is not None:
            ax.scatter(*chosen[:2], s=110, facecolors='none', edgecolors=color('dssa'),
                       linewidths=2, zorder=6, label='chosen design')
        ax.set_xlabel(f'{names[0]} ({goals[0]})')
        ax.set_ylabel(f'{names[1]} ({goals[1]})')
    else:
        n = np.arange(len(p))
        ax.scatter(n[feasible], p[feasible, 0], s=14, c='#808080', label='feasible trials')
        ax.scatter(n[~feasible], p[~feasible, 0], s=18, marker='x', c='#d62728',
                   label='infeasible trials')
        if start is not None:
            ax.axhline(start[0], c='k', ls=':', label='starting design')
        if chosen is not None:
            ax.axhline(chosen[0], c=color('dssa'), label='best design')
        ax.set_xlabel('trial')
        ax.set_ylabel(f'{names[0]} ({goals[0]})')
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    return save_figure(fig, path)


def characteristic(path: Path, curves: dict, strokes: dict, title: str) -> Path:
    """Force against velocity (``curves``: label -> (v, F)) and against stroke
    at a fixed stroke velocity (``strokes``: label -> (x, F_rebound, F_compression))."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2))
    for i, (label, (v, f)) in enumerate(curves.items()):
        a.plot(v, f, c=color(label, i), label=label)
    a.set_xlabel('stroke velocity (m/s)')
    a.set_ylabel('damper force, tension positive (N)')
    a.set_title('force against velocity (quasi-static)')
    a.legend()
    for i, (label, (x, fr, fc)) in enumerate(strokes.items()):
        b.plot(1000 * x, fr, c=color(label, i), label=f'{label}, rebound')
        b.plot(1000 * x, fc, c=color(label, i), ls='--', label=f'{label}, compression')
    b.set_xlabel('stroke (mm)')
    b.set_ylabel('damper force (N)')
    b.set_title('force against stroke at 0.1 m/s')
    b.legend()
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)
