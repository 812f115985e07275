"""Receiver decoder: edge streams -> widths, with jitter, glitches, wraps and loss."""

from __future__ import annotations

import random

from megafc._fc import ffi, lib


def new_rc():
    rc = ffi.new("rc_t *")
    lib.rc_init(rc)
    return rc


def feed_frame(rc, widths, start_us, now_us, jitter=0.0, rng=None):
    """Sequential channel pulses as a PPM-derived receiver sends them; stamps in 0.5 us."""
    t = start_us
    levels = 0
    for ch, w in enumerate(widths):
        dj = rng.uniform(-jitter, jitter) if rng else 0.0
        levels |= 1 << ch
        lib.rc_feed(rc, levels, int(t * 2) & 0xFFFF, now_us)
        t += w + dj
        levels &= ~(1 << ch)
        lib.rc_feed(rc, levels, int(t * 2) & 0xFFFF, now_us)
    return t


def test_decodes_widths_exactly():
    rc = new_rc()
    feed_frame(rc, [1100, 1300, 1500, 1700, 1900], 1000, 5000)
    assert list(rc.width_us) == [1100, 1300, 1500, 1700, 1900]
    assert rc.pulses == 5 and rc.glitches == 0


def test_jittered_stream_stays_within_jitter():
    rc = new_rc()
    rng = random.Random(4)
    for frame in range(200):
        feed_frame(rc, [1200, 1400, 1600, 1800, 1000], frame * 20000, frame * 20000 + 12000,
                       jitter=3.0, rng=rng)
        for ch, w in enumerate([1200, 1400, 1600, 1800, 1000]):
            assert abs(rc.width_us[ch] - w) <= 4
    assert rc.pulses == 1000


def test_timer_wrap_inside_a_pulse():
    rc = new_rc()
    # Rise 500 ticks before the 16-bit wrap, fall 2500 ticks later (1250 us).
    lib.rc_feed(rc, 0x01, 0xFFFF - 499, 10)
    lib.rc_feed(rc, 0x00, (0xFFFF - 499 + 2500) & 0xFFFF, 10)
    assert rc.width_us[0] == 1250


def test_glitches_rejected_and_last_valid_kept():
    rc = new_rc()
    feed_frame(rc, [1500] * 5, 0, 100)
    # A 300 us spike and a 3 ms stuck-high pulse on roll: both rejected.
    lib.rc_feed(rc, 0x01, 0, 200)
    lib.rc_feed(rc, 0x00, 600, 200)
    lib.rc_feed(rc, 0x01, 1000, 300)
    lib.rc_feed(rc, 0x00, 1000 + 6000, 300)
    assert rc.width_us[0] == 1500
    assert rc.glitches == 2
    assert rc.last_valid_us[0] == 100


def test_first_falling_edge_after_boot_ignored():
    # The receiver was mid-pulse at boot: the pin was already high, so the first edge is a fall
    # whose rise was never stamped. It must not produce a width.
    rc = new_rc()
    rc.levels = 0x01
    lib.rc_feed(rc, 0x00, 500, 0)
    assert rc.pulses == 0 and not rc.seen[0]


def test_freshness_and_loss():
    rc = new_rc()
    feed_frame(rc, [1500, 1500, 1000, 1500], 0, 1000)
    assert lib.rc_sticks_fresh(rc, 1000 + 199_000, 200_000)
    assert not lib.rc_sticks_fresh(rc, 1000 + 201_000, 200_000)
    # The aux channel never arrived: it is not fresh, yet the sticks are.
    assert not lib.rc_fresh(rc, 4, 1000, 200_000)


def test_freshness_survives_time_wrap():
    rc = new_rc()
    base = 0xFFFFFFFF - 5000
    feed_frame(rc, [1500] * 4, 0, base)
    assert lib.rc_sticks_fresh(rc, (base + 100_000) & 0xFFFFFFFF, 200_000)
