"""`megafc telemetry --connect URL [--log FILE.tlog] [--duration S] [--json]`: live view.

Shows attitude, rates, RC inputs, ESC pulses, battery, loop load, link quality and status texts,
redrawn four times a second on a terminal (a line a second when the output is not a terminal).
`--log` records every frame to a standard .tlog (`megafc plot`, `mavlogdump.py`, MAVProxy read
it); `--json` prints one summary object at the end (latest values, message rates, link counts).
It asks the vehicle for the default rate of every stream it shows (another ground station may
have slowed them), again after each reconnect; a lost serial or TCP link is reopened and a
silent UDP link waited for, and the screen says which. Status texts are shown in printable
ASCII only.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import deque
from typing import Any

from pymavlink import mavutil

from megafc import args as a
from megafc.link.connection import Connection
from megafc.tools.common import add_connect_args, open_link, print_json

SEVERITY = ("EMERG", "ALERT", "CRIT", "ERROR", "WARN", "NOTICE", "INFO", "DEBUG")
STATE = {0: "uninit", 1: "boot", 2: "calibrating", 3: "standby", 4: "active", 5: "critical",
         6: "emergency", 7: "poweroff", 8: "terminating"}
_M = mavutil.mavlink
# The streams on the screen; an interval of 0 asks for the vehicle's default rate.
SHOWN_STREAMS = (_M.MAVLINK_MSG_ID_ATTITUDE, _M.MAVLINK_MSG_ID_SYS_STATUS,
                 _M.MAVLINK_MSG_ID_RC_CHANNELS, _M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
                 _M.MAVLINK_MSG_ID_RAW_IMU, _M.MAVLINK_MSG_ID_ATTITUDE_TARGET)


def request_streams(conn: Connection) -> None:
    """SET_MESSAGE_INTERVAL(msg, 0) for every shown stream: the vehicle's defaults again."""
    for msgid in SHOWN_STREAMS:
        conn.send(conn.mav.command_long_encode(
            conn.target_system, conn.target_component, _M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
            float(msgid), 0.0, 0, 0, 0, 0, 0))


class View:
    """The latest value of everything worth showing, updated message by message."""

    def __init__(self) -> None:
        self.values: dict[str, Any] = {}
        self.texts: deque[str] = deque(maxlen=6)
        self.all_texts: list[dict[str, Any]] = []
        self.counts: dict[str, int] = {}
        self.t0 = time.monotonic()

    def update(self, m: Any) -> None:
        t = m.get_type()
        self.counts[t] = self.counts.get(t, 0) + 1
        v = self.values
        if t == "ATTITUDE":
            v["roll_deg"], v["pitch_deg"], v["yaw_deg"] = (math.degrees(x)
                                                           for x in (m.roll, m.pitch, m.yaw))
            v["p_dps"], v["q_dps"], v["r_dps"] = (math.degrees(x)
                                                  for x in (m.rollspeed, m.pitchspeed,
                                                            m.yawspeed))
        elif t == "HEARTBEAT" and m.get_srcComponent() == 1:
            v["armed"] = bool(m.base_mode & _M.MAV_MODE_FLAG_SAFETY_ARMED)
            v["mode"] = mavutil.mode_string_v10(m)
            v["state"] = STATE.get(m.system_status, str(m.system_status))
        elif t == "SYS_STATUS":
            v["battery_v"] = None if m.voltage_battery == 65535 else m.voltage_battery / 1000.0
            v["load_percent"] = m.load / 10.0
            v["overruns"] = m.errors_count1
            v["link_errors"] = m.errors_comm
            v["sensors_health"] = m.onboard_control_sensors_health
        elif t == "RC_CHANNELS":
            v["rc_us"] = [m.chan1_raw, m.chan2_raw, m.chan3_raw, m.chan4_raw, m.chan5_raw]
        elif t == "SERVO_OUTPUT_RAW":
            v["esc_us"] = [m.servo1_raw, m.servo2_raw, m.servo3_raw, m.servo4_raw]
        elif t == "RAW_IMU":
            v["acc_mg"] = [m.xacc, m.yacc, m.zacc]
            v["mag_mgauss"] = [m.xmag, m.ymag, m.zmag]
        elif t == "ATTITUDE_TARGET":
            v["thrust"] = m.thrust
        elif t == "STATUSTEXT":
            sev = SEVERITY[m.severity] if m.severity < len(SEVERITY) else str(m.severity)
            text = a.ascii_text(str(m.text))  # peer bytes: never raw escapes on a terminal
            self.texts.append(f"{sev:<6} {text}")
            self.all_texts.append({"severity": sev, "text": text})

    def rates(self) -> dict[str, float]:
        dt = max(1e-3, time.monotonic() - self.t0)
        return {k: round(n / dt, 2) for k, n in sorted(self.counts.items())}

    def screen(self, conn: Connection) -> str:
        v = self.values

        def f(key: str, fmt: str = "{:7.1f}") -> str:
            x = v.get(key)
            return "      -" if x is None else fmt.format(x)

        def lst(key: str) -> str:
            x = v.get(key)
            return " ".join(f"{i:5d}" for i in x) if x else "-"

        s = conn.stats
        lines = [
            f"megafc telemetry  {conn.url}  sys {conn.target_system}   "
            f"{'ARMED' if v.get('armed') else 'disarmed'}  {v.get('mode', '-')}  "
            f"{v.get('state', '-')}",
            f"attitude  roll {f('roll_deg')}  pitch {f('pitch_deg')}  yaw {f('yaw_deg')}  deg",
            f"rates     p    {f('p_dps')}  q     {f('q_dps')}  r   {f('r_dps')}  deg/s",
            f"RC in     {lst('rc_us')}  us (roll pitch thr yaw aux)",
            f"ESC out   {lst('esc_us')}  us (M1..M4)",
            f"battery   {f('battery_v', '{:6.2f}')} V   load {f('load_percent')} %   "
            f"overruns {v.get('overruns', '-')}",
            f"link      {conn.status}  {s.received} frames  {s.lost} lost "
            f"({s.loss_percent:.1f} %)  "
            f"{s.bad_frames} bad  {s.reconnects} reconnects   "
            f"ATTITUDE {self.rates().get('ATTITUDE', 0):.0f} Hz",
            "messages:",
            *(f"  {t}" for t in self.texts),
        ]
        return "\n".join(lines)

    def summary(self, conn: Connection) -> dict[str, Any]:
        return {"url": conn.url, "sysid": conn.target_system,
                "seconds": round(time.monotonic() - self.t0, 2), "values": self.values,
                "rates_hz": self.rates(), "link": conn.stats.as_dict(),
                "statustext": self.all_texts}


def run(args: argparse.Namespace) -> int:
    conn = open_link(args, tlog=args.log)
    if conn is None:
        return 2
    view = View()
    if conn.last_heartbeat is not None:
        view.update(conn.last_heartbeat)
    request_streams(conn)
    conn.on_reconnect = lambda: request_streams(conn)
    tty = sys.stdout.isatty() and not args.json
    end = None if args.duration is None else time.monotonic() + args.duration
    next_draw = time.monotonic()
    try:
        while end is None or time.monotonic() < end:
            m = conn.recv(timeout=0.05)
            if m is not None and m.get_srcSystem() == conn.target_system:
                view.update(m)
            now = time.monotonic()
            if not args.json and now >= next_draw:
                if tty:
                    print("\033[H\033[J" + view.screen(conn), flush=True)
                    next_draw = now + 0.25
                else:
                    v = view.values
                    print(f"t={now - view.t0:6.1f}s roll={v.get('roll_deg', 0):6.1f} "
                          f"pitch={v.get('pitch_deg', 0):6.1f} armed={v.get('armed')} "
                          f"frames={conn.stats.received} lost={conn.stats.lost} "
                          f"link={conn.status}", flush=True)
                    next_draw = now + 1.0
    except KeyboardInterrupt:
        pass
    finally:
        conn.close()
    if args.json:
        print_json(view.summary(conn))
    elif args.log:
        print(f"log: {args.log}", file=sys.stderr)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("telemetry", help="live telemetry view and .tlog recorder",
                       description=__doc__)
    add_connect_args(p)
    p.add_argument("--log", type=a.output_file, metavar="FILE.tlog", help="record a .tlog")
    p.add_argument("--duration", type=a.duration, metavar="S", help="stop after S seconds")
    p.add_argument("--json", action="store_true", help="print a JSON summary at the end")
    p.set_defaults(func=run)
