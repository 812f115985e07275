"""AVR figures of MAVLink signing for `make bench`, measured in simavr on the real image.

With a key set (SETUP_SIGNING), a pymavlink ground station sends signed COMMAND_LONGs
(SET_MESSAGE_INTERVAL of ATTITUDE: a cheap handler, so what is measured is the signing) at 20 per
second (more than `megafc` tools or MAVProxy send) and then at the full 115200 baud line rate
(~180 per second), disarmed and armed at 1400 us throttle. Reported per phase: ticks, tick
max/mean, overruns, signed frames verified per second and dropped as "verifier busy"; and, from
the harness's per-function profile, SHA-256 cycles per compression block and all signing work
(gate, hashing, checks) per verified frame. `--unsigned` sends the same frames unsigned to a
board without a key: the difference is what signing costs.
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
import time
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from megafc.hil import harness

KEY = hashlib.sha256(b"megafc bench").digest()
EPOCH_2015 = 1420070400
STATS_FIELDS = ["verified", *[f"refused{i}" for i in range(8)], "blocks", "ts_saves"]
BUSY = 5
TOOLS_PER_100MS = 2   # 20 signed commands/s: above what `megafc params set` or MAVProxy send
LINE_PER_100MS = 18   # 18 x 58 B per 100 ms: the whole 115200 baud line


def _counters(h: harness.Hil) -> dict[str, int]:
    addr, size = h.sym("auth_stats")
    vals = struct.unpack(f"<{size // 4}I", h.peek(addr, size))
    return dict(zip(STATS_FIELDS, vals, strict=True))


def _flood(h: harness.Hil, link: Any, seconds: float, per_100ms: int) -> dict[str, Any]:
    """per_100ms signed PARAM_SETs every 100 ms for `seconds`, profiled."""
    before = _counters(h)
    h.stats_reset()
    h.cmd("profile clear")
    h.cmd("profile on")
    steps = int(seconds / 0.1)
    for _ in range(steps):
        data = b"".join(link.command_long_encode(
            1, 1, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0, mavlink2.MAVLINK_MSG_ID_ATTITUDE,
            20000, 0, 0, 0, 0, 0).pack(link) for _ in range(per_100ms))
        h.uart_rx(data)
        h.run_us(100_000)
        h.uart_tx()
    h.cmd("profile off")
    st = h.stats()
    prof = dict(kv.split("=", 1) for kv in h.cmd("profile top 400")[1:])
    after = _counters(h)
    d = {k: after[k] - before[k] for k in after}
    sha = sum(int(v) for k, v in prof.items() if k.startswith("sha256_"))
    auth = sum(int(v) for k, v in prof.items() if k.startswith(("sha256_", "mav_auth_")))
    return {"ticks": int(st["ticks"]), "tick_max": int(st["tick_max"]),
            "tick_mean": float(st["tick_mean"]), "overruns": int(st["overruns"]),
            "verified_per_s": d["verified"] / seconds, "busy_per_s": d[f"refused{BUSY}"] / seconds,
            "blocks": d["blocks"], "sha_cycles_per_block": sha / d["blocks"] if d["blocks"] else 0,
            "cycles_per_frame": auth / d["verified"] if d["verified"] else 0, "counters": d}


def start_signing(h: harness.Hil, link: mavlink2.MAVLink, key: bytes, ts: int) -> None:
    """Gives the board `key` by SETUP_SIGNING (from the USB side, as a ground station's first
    setup does) and signs what `link` sends from then on, from timestamp `ts` + 1."""
    h.uart_rx(link.setup_signing_encode(1, 1, list(key), ts).pack(link))
    h.run_us(500_000)
    h.uart_tx()
    link.signing.secret_key = key
    link.signing.sign_outgoing = True
    link.signing.timestamp = ts + 1


def measure(seconds: float = 2.0, build: bool = True, signed: bool = True) -> dict[str, Any]:
    if build:
        harness.build()
    link = mavlink2.MAVLink(None, srcSystem=255, srcComponent=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    ts = int((time.time() - EPOCH_2015) * 1e5)
    out: dict[str, Any] = {}
    with harness.Hil() as h:
        h.still_mpu6050()
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(6_000_000)  # boot + gyro calibration
        if signed:
            start_signing(h, link, KEY, ts)
        out["disarmed_tools"] = _flood(h, link, seconds, TOOLS_PER_100MS)
        out["disarmed_line"] = _flood(h, link, seconds, LINE_PER_100MS)
        h.rc(1500, 1500, 1000, 1000)  # arming gesture, longer than ARM_HOLD (1 s)
        h.run_us(1_500_000)
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(1_000_000)
        if h.fc_uint("arm.state") == h.enums["ARM_ARMED"]:
            h.rc(1500, 1500, 1400, 1500)
            h.run_us(200_000)
            out["armed_tools"] = _flood(h, link, seconds, TOOLS_PER_100MS)
            out["armed_line"] = _flood(h, link, seconds, LINE_PER_100MS)
        else:
            out["armed_tools"] = out["armed_line"] = None
    return out


def table(r: dict[str, Any]) -> str:
    lines = ["MAVLink signing on the AVR (signed COMMAND_LONGs: 20/s = tools, 180/s = line rate)"]
    for name in ("disarmed_tools", "disarmed_line", "armed_tools", "armed_line"):
        p = r.get(name)
        if not p:
            lines.append(f"  {name:<14} (did not arm)")
            continue
        lines.append(
            f"  {name:<14} tick max {p['tick_max']:>6} mean {p['tick_mean']:>7.0f} overruns "
            f"{p['overruns']}; verified {p['verified_per_s']:.1f}/s, busy-dropped "
            f"{p['busy_per_s']:.1f}/s; SHA-256 {p['sha_cycles_per_block']:.0f} cycles/block, "
            f"{p['cycles_per_frame']:.0f} cycles per signed frame")
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    r = measure(signed="--unsigned" not in sys.argv)
    print(json.dumps(r, indent=2) if "--json" in sys.argv else table(r))
