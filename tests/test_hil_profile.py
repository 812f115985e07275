"""The simavr harness's measurements: the profiler accounts for every busy cycle (per function,
per loop stage, per interrupt vector), the binary tick exchange carries inputs and outputs, the
board figures (ESC frame jitter, free stack) come from the pins and the SP, and a refused
parameter set on the AVR image raises as in SIL."""

from __future__ import annotations

import struct

import pytest

from megafc.hil import harness
from megafc.sil.chips import MPU_ADDR, REG_ACCEL_XOUT_H

_missing = harness.toolchain_missing()
pytestmark = pytest.mark.skipif(_missing is not None, reason=f"AVR toolchain absent: {_missing}")

LEVEL = struct.pack(">7h", 0, 0, 4096, 0, 0, 0, 0)


@pytest.fixture(scope="module")
def profiled():
    """A still MPU6050 board, 1 s of its loop profiled after boot and calibration."""
    harness.build()
    with harness.Hil() as h:
        h.i2c_dev(MPU_ADDR)
        h.i2c_set(MPU_ADDR, 0x75, bytes([0x68]))
        h.i2c_set(MPU_ADDR, REG_ACCEL_XOUT_H, LEVEL)
        h.i2c_noise(MPU_ADDR, 0x42)  # TEMP_OUT_L flips: a still sensor, not a frozen one
        h.rc(1500, 1500, 1000, 1500)
        h.run_us(3_000_000)
        h.stats_reset()
        h.profile(True)
        h.run_us(1_000_000)
        h.profile(False)
        yield h.profile_table("funcs"), h.profile_table("stages"), h.stats()


def test_every_busy_cycle_is_attributed_once(profiled):
    (head, funcs), (_, stages), st = profiled
    busy = head["busy"]
    assert busy > 0 and head["ticks"] >= 249
    # Flash is partitioned by symbol: the function table sums to exactly what was counted, and
    # that is every cycle the CPU was awake.
    assert sum(v[0] for v in funcs.values()) == head["total"]
    assert sum(v[0] for v in stages.values()) == head["total"]
    assert abs(head["total"] - busy) <= 0.01 * busy
    # The cycles counted while a tick ran are the ticks' measured latencies.
    assert abs(head["in_tick"] - head["tick_sum"]) <= 0.01 * head["tick_sum"]
    # (tick_mean is printed to 0.1 cycle)
    assert head["tick_sum"] == pytest.approx(float(st["tick_mean"]) * int(st["ticks"]),
                                             abs=0.05 * int(st["ticks"]) + 1)


def test_stages_and_vectors_are_named(profiled):
    _, (_, stages), _ = profiled
    for name in ("stage:sensor_read", "stage:mavlink", "stage:receiver", "stage:estimate",
                 "stage:control", "stage:status", "isr:TIMER3_OVF", "isr:TWI", "isr:PCINT0"):
        assert stages.get(name, [0])[0] > 0, name
    # the worst tick's composition adds up to (at most) its latency
    worst = sum(v[2] for v in stages.values())
    assert 0 < worst <= profiled[1][0]["worst_tick"]


def test_float_helpers_get_their_own_cycles(profiled):
    (_, funcs), _, _ = profiled
    # avr-libc's shared float code: each entry point and helper is its own range, none of them
    # the whole total (the overlapping-symbol profile gave one helper 99 %).
    total = sum(v[0] for v in funcs.values())
    assert max(v[0] for v in funcs.values()) < 0.5 * total
    assert "fc_tick_core" in funcs and "__vector_39" in funcs


def test_binary_tick_carries_inputs_and_outputs():
    harness.build()
    with harness.Hil() as h:
        h.i2c_dev(MPU_ADDR)
        h.i2c_set(MPU_ADDR, 0x75, bytes([0x68]))
        h.watch_field("ticks")
        h.watch_field("rc.width_us")
        r = None
        for _ in range(300):  # 1.2 s: boot, then pulses decoded
            r = h.tick(harness.FRAME_CYCLES, 3340, (1234, 1500, 1000, 1600, 1500),
                       ((MPU_ADDR, REG_ACCEL_XOUT_H, LEVEL),))
        assert r is not None
        ticks, widths = h.watched_values(r)
        assert ticks > 200
        # decoded within the receiver ISR's latency (a TWI interrupt in progress: ~6 us)
        got = list(struct.unpack("<5H", widths))[:4]
        assert all(abs(g - w) <= 8 for g, w in zip(got, (1234, 1500, 1000, 1600), strict=True))
        # disarmed; simavr moves a compare output at an instruction boundary (<= 4 cycles)
        assert r.esc_us == pytest.approx((1000.0,) * 4, abs=0.26)
        assert r.period_us == pytest.approx((4000.0,) * 4, abs=0.26)
        # runs end on an instruction boundary; the next one makes up for it: no drift
        assert 0 <= r.cycle - 300 * harness.FRAME_CYCLES < 8


def test_hil_report_board_figures_and_refused_set():
    from megafc.hil.backend import HilBackend
    from megafc.sil.native import ParamError

    b = HilBackend()
    try:
        b.boot("mpu6050", (128, 128, 128))
        with pytest.raises(ParamError, match="ANGLE_MAX"):
            b.set_param("ANGLE_MAX", 99.0)  # out of range: the firmware keeps 33
        assert b.param("ANGLE_MAX") == 33.0
        b.set_param("ANGLE_MAX", 30.0)
        assert b.param("ANGLE_MAX") == 30.0
        b.stats_reset()
        for _ in range(250):
            b.tick(0, LEVEL, None, 700, (1500, 1500, 1000, 1500, 1000))
        fig = b.board_figures()
    finally:
        b.close()
    assert fig["loop_cycles"]["ticks"] >= 249
    assert 0 < fig["loop_cycles"]["mean"] <= fig["loop_cycles"]["max"] < harness.FRAME_CYCLES
    assert 0 < fig["cpu_load_pct"]["mean"] <= fig["cpu_load_pct"]["max"] < 100
    assert fig["esc_period_jitter_us"] <= 1.0
    assert fig["stack_free_min_bytes"] >= 1024
    assert fig["emulated_mhz"] > 0


def test_bare_reference_speed_runs():
    harness.build()
    r = harness.bare_speed(0.2)
    assert set(r) == {"bare", "harness", "harness_profile"}
    assert all(v > 0 for v in r.values())
