"""The entry point (firmware/src/loop.c): the order every target runs, and the seams it keeps.

The flight core must not reach into the link (no telemetry/ include below loop.c), the simulated
I2C bus is no part of the HAL, and the tick scheduler's verdict crosses loop.c: a tick that
carries slow work sends no periodic stream, while the stream keeps its rate.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from megafc.sil.native import Firmware

SRC = Path(__file__).resolve().parents[1] / "firmware" / "src"
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def includes(path: Path) -> list[str]:
    return INCLUDE.findall(path.read_text())


def test_flight_core_includes_nothing_of_the_link():
    core = [SRC / "fc.c", SRC / "fc.h", SRC / "fc_imu.c", SRC / "fc_safety.c"]
    for folder in ("status", "flight", "sensors", "drivers", "rx", "config"):
        core += sorted((SRC / folder).glob("*.[ch]"))
    bad = [(p.relative_to(SRC), inc) for p in core for inc in includes(p)
           if inc.startswith("telemetry/")]
    assert bad == []
    # loop.c is where the two meet
    assert {"fc.h", "telemetry/mav.h"} <= set(includes(SRC / "loop.c"))


def test_entry_points_call_the_loop_not_the_core():
    main = (SRC / "main_avr.c").read_text()
    assert "loop_init(" in main and "loop_tick(" in main
    assert "fc_tick" not in main and "fc_init" not in main


def test_simulated_bus_is_not_hal():
    assert not list((SRC / "hal").rglob("vbus*"))
    assert (SRC / "sim" / "vbus.c").exists()
    for p in (SRC / "hal").rglob("*.[ch]"):
        for inc in includes(p):
            assert not inc.startswith("hal/native/vbus"), (p, inc)


def _attitude_frames(data: bytes, parser: mavlink2.MAVLink) -> int:
    n = 0
    for b in data:
        m = parser.parse_char(bytes([b]))
        if m is not None and m.get_type() == "ATTITUDE":
            n += 1
    return n


def test_slow_ticks_hold_the_streams_and_the_rate_survives():
    fw = Firmware(imu="mpu9250", erase_eeprom=True)
    fw.boot(0)
    parser = mavlink2.MAVLink(None)
    parser.robust_parsing = True
    for _ in range(250):  # past the boot burst and the start-up calibration's first second
        fw.tick()
        fw.uart_tx()
    slow_ticks = sent_on_slow = sent = 0
    ticks = 1000  # 4 s
    for _ in range(ticks):
        fw.tick()
        n = _attitude_frames(fw.uart_tx(), parser)
        s = fw.state.sched
        slow = bool(s.acc_due or s.bat_due or s.safe_due)
        slow_ticks += slow
        sent += n
        if slow:
            sent_on_slow += n
    assert slow_ticks > ticks // 4  # the schedule does carry slow work on many ticks
    assert sent_on_slow == 0
    # MAV_RATE_ATT (50 Hz by default) is kept: postponed frames are sent on the next free tick
    assert abs(sent - 50 * ticks * 0.004) <= 4


def test_param_cache_rebuilds_on_change_and_holds_when_asked():
    from megafc._fc import ffi, lib

    fw = Firmware(imu="mpu9250", erase_eeprom=True)
    fw.boot(0)
    c = ffi.new("param_cache_t *")
    assert lib.param_cache_stale(c, True)  # a first build is never held
    assert not lib.param_cache_stale(c, False)
    i = lib.param_find(b"ANGLE_MAX")
    assert lib.param_set(i, float(lib.param_values[i]) + 1.0) == lib.PARAM_OK
    assert not lib.param_cache_stale(c, True)  # held: the old values stay
    assert lib.param_cache_stale(c, False)
    assert not lib.param_cache_stale(c, False)
    # one cache per user: another one is unbuilt until its first call
    d = ffi.new("param_cache_t *")
    assert lib.param_cache_stale(d, False)
