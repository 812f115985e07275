"""PNG plots of lab flights: the paths in 3D against the reference (thesis Fig. 5-14 style)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only: no display on CI or over ssh
import matplotlib.pyplot as plt
import numpy as np

from megafc.lab.runner import LabLog
from megafc.lab.trajectory import SPLINE_OBSTACLES, Box, Trajectory


def _box(ax: Any, box: Box) -> None:
    """The edges of an obstacle, z up."""
    (x0, y0, z0), (x1, y1, z1) = box.lo, box.hi
    for xs, ys, zs in (([x0, x1], [y0, y0], [z0, z0]), ([x0, x1], [y1, y1], [z0, z0]),
                       ([x0, x1], [y0, y0], [z1, z1]), ([x0, x1], [y1, y1], [z1, z1]),
                       ([x0, x0], [y0, y1], [z0, z0]), ([x1, x1], [y0, y1], [z0, z0]),
                       ([x0, x0], [y0, y1], [z1, z1]), ([x1, x1], [y0, y1], [z1, z1]),
                       ([x0, x0], [y0, y0], [z0, z1]), ([x1, x1], [y0, y0], [z0, z1]),
                       ([x0, x0], [y1, y1], [z0, z1]), ([x1, x1], [y1, y1], [z0, z1])):
        ax.plot(xs, ys, [-z for z in zs], color="tab:red", lw=0.8, alpha=0.7)


def paths(logs: dict[str, LabLog], title: str, out: Path,
          traj: Trajectory | None = None) -> None:
    """Every controller's flown path (tracking phase) over the reference, z up; the spline's
    obstacles and the landing pad's track where the trajectory has them."""
    fig = plt.figure(figsize=(11, 5.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax_err = fig.add_subplot(1, 2, 2)
    if traj is not None and traj.name == "spline":
        for box in SPLINE_OBSTACLES:
            _box(ax, box)
    if traj is not None and traj.pad is not None:
        track = np.array([traj.pad.position(t) for t in np.linspace(0.0, 12.0, 50)])
        ax.plot(track[:, 0], track[:, 1], -track[:, 2], color="0.5", lw=3, alpha=0.6,
                label="pad (12 s)")
    ref_drawn = False
    for name, log in logs.items():
        sel = np.array([ph == "track" for ph in log.phase])
        if not sel.any():
            continue
        pos = np.array(log.pos)[sel]
        ref = np.array(log.ref)[sel]
        t = np.array(log.t)[sel]
        if not ref_drawn:
            ax.plot(ref[:, 0], ref[:, 1], -ref[:, 2], "k--", lw=1.0, label="reference")
            ref_drawn = True
        ax.plot(pos[:, 0], pos[:, 1], -pos[:, 2], lw=1.2, label=name)
        ax_err.plot(t - t[0], 100.0 * np.linalg.norm(ref - pos, axis=1), lw=1.0, label=name)
    ax.set_xlabel("x north [m]")
    ax.set_ylabel("y east [m]")
    ax.set_zlabel("altitude [m]")
    ax.legend(loc="upper left", fontsize=8)
    ax_err.set_xlabel("time on the trajectory [s]")
    ax_err.set_ylabel("position error [cm]")
    ax_err.grid(True, alpha=0.3)
    ax_err.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
