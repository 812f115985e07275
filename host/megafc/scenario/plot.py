"""The flight at a glance: attitude (setpoint, true, estimate), altitude, ESC pulses, battery."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only: no display on CI or over ssh
import matplotlib.pyplot as plt
import numpy as np

from megafc.scenario.log import FlightLog


def _shade_phases(ax: Any, log: FlightLog) -> None:
    """Grey bands where the scored phases (hover, steps) run."""
    t = log["t"]
    for label in log.phases:
        if label != "hover" and not label.startswith("step_"):
            continue
        m = log.mask(label)
        idx = np.nonzero(m)[0]
        if idx.size:
            ax.axvspan(t[idx[0]], t[idx[-1]], color="0.92", zorder=0)


def plot_flight(log: FlightLog, report: dict[str, Any], path: Path) -> None:
    t = log["t"]
    fig, axes = plt.subplots(5, 1, figsize=(11, 12), sharex=True,
                             gridspec_kw={"height_ratios": [3, 3, 2, 2, 1.5]})
    title = (f"{report['scenario']} / {report['preset']} / seed {report['seed']} "
             f"({report['backend']}): {report['final_state']}")
    fig.suptitle(title, fontsize=12)
    for ax, name in zip(axes[:2], ("roll", "pitch"), strict=True):
        _shade_phases(ax, log)
        ax.plot(t, np.degrees(log[f"sp_{name}"]), color="k", lw=1.0, ls="--", label="setpoint")
        ax.plot(t, np.degrees(log[name]), color="tab:blue", lw=1.2, label="true")
        ax.plot(t, np.degrees(log[f"est_{name}"]), color="tab:orange", lw=0.9, alpha=0.9,
                label="firmware estimate")
        rms = report["attitude_rms_deg"][name]
        est = report["estimate_error_rms_deg"][name]
        ax.set_ylabel(f"{name} [deg]")
        ax.set_title(f"{name}: tracking RMS {rms if rms is None else f'{rms:.3f}'} deg in "
                     f"hover, estimate RMS {est if est is None else f'{est:.3f}'} deg",
                     fontsize=9, loc="left")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    ax = axes[2]
    _shade_phases(ax, log)
    ax.plot(t, log["alt_target"], color="k", lw=1.0, ls="--", label="pilot's target")
    ax.plot(t, log["alt"], color="tab:green", lw=1.2, label="altitude")
    ax.set_ylabel("altitude [m]")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[3]
    for i, color in enumerate(("tab:red", "tab:purple", "tab:brown", "tab:cyan"), start=1):
        ax.plot(t, log[f"esc{i}"], color=color, lw=0.7, label=f"M{i}")
    ax.set_ylabel("ESC pulse [us]")
    ax.legend(loc="upper right", fontsize=8, ncol=4)
    ax.grid(alpha=0.3)
    ax = axes[4]
    ax.plot(t, log["vbat"], color="tab:olive", lw=1.0, label="battery (true)")
    ax.plot(t, log["fc_vbat"], color="k", lw=0.8, ls=":", label="firmware reading")
    ax.set_ylabel("battery [V]")
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    for f in report.get("faults", []):
        if f.get("injected_s") is not None:  # a fault scenario: mark when it struck
            for ax in axes:
                ax.axvline(f["injected_s"], color="tab:red", lw=1.0, ls=":")
            axes[0].annotate(f["fault"], (f["injected_s"], 1.0), xycoords=("data", "axes fraction"),
                             color="tab:red", fontsize=8, ha="left", va="top")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
