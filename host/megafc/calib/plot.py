"""PNG of a calibration: raw and calibrated samples in three projections, fitted sphere."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from megafc.calib.fit import FitResult


def plot_fit(m: np.ndarray, res: FitResult, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    b = np.asarray(res.offset_mG)
    w = np.asarray(res.soft_iron)
    cal = (m - b) @ w if res.fitness_mG == res.fitness_mG else None
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
    t = np.linspace(0, 2 * np.pi, 200)
    for ax, (i, j, name) in zip(axes, ((0, 1, "x-y"), (0, 2, "x-z"), (1, 2, "y-z")),
                                strict=True):
        ax.plot(m[:, i], m[:, j], ".", ms=2, color="tab:red", label="raw")
        if cal is not None:
            ax.plot(cal[:, i], cal[:, j], ".", ms=2, color="tab:blue", label="calibrated")
            r = res.field_mG
            ax.plot(r * np.cos(t), r * np.sin(t), "k-", lw=0.8, label=f"sphere {r:.0f} mG")
        ax.set_title(f"{name} [mG]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    status = "accepted" if res.accepted else f"refused: {res.reason}"
    fig.suptitle(f"magnetometer calibration: {len(m)} samples, coverage "
                 f"{res.coverage_pct:.0f} %, fitness {res.fitness_mG:.2f} mG -- {status}",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
