"""How fast the lab flies, against a reference measured in the same run.

The machine's speed swings (shared cores), so an absolute real-time factor says little on its
own. Every in-process flight also times the SIL lockstep inside it (the plant's physics and
the firmware's tick, which the lab's code cannot make faster; `LocalVehicle.lockstep_wall`):
the lockstep's real-time factor is the reference, measured under the same load at the same
moment, and `lab_over_lockstep` is the share of its speed the whole flight keeps (1.0 = the
link, the feedback, the controller and the log cost nothing).

    python -m megafc.lab.bench [--trajectory helix] [--controller lqg] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics

from megafc.lab.runner import LabConfig, fly

KEYS = ("realtime_factor", "lockstep_realtime_factor", "lab_over_lockstep")


def run(trajectory: str = "helix", controller: str = "lqg", repeat: int = 3,
        seed: int = 1) -> list[dict[str, float]]:
    """`repeat` flights' speed figures, then their medians."""
    runs = []
    for _ in range(repeat):
        rep, _log = fly(LabConfig(trajectory=trajectory, controller=controller, seed=seed))
        runs.append({k: float(rep[k]) for k in KEYS})  # type: ignore[arg-type]
    return [*runs, {k: statistics.median(r[k] for r in runs) for k in KEYS}]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m megafc.lab.bench", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trajectory", default="helix")
    ap.add_argument("--controller", default="lqg")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    r = run(a.trajectory, a.controller, a.repeat, a.seed)
    if a.json:
        print(json.dumps({"trajectory": a.trajectory, "controller": a.controller,
                          "runs": r[:-1], "median": r[-1]}))
        return 0
    for i, x in enumerate(r):
        name = f"run {i + 1}" if i < len(r) - 1 else "median"
        print(f"{name}: lab {x['realtime_factor']:5.1f}x real time, lockstep alone "
              f"{x['lockstep_realtime_factor']:5.1f}x, lab/lockstep {x['lab_over_lockstep']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
