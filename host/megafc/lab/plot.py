"""PNG plots of lab flights: the paths in 3D against the reference (thesis Fig. 5-14 style)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on CI or over ssh
import matplotlib.pyplot as plt
import numpy as np

from megafc.lab.runner import LabLog


def paths(logs: dict[str, LabLog], title: str, out: Path) -> None:
    """Every controller's flown path (tracking phase) over the reference, z up."""
    fig = plt.figure(figsize=(11, 5.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax_err = fig.add_subplot(1, 2, 2)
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
