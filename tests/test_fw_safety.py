"""Failsafe building blocks through cffi: land detector, vertical estimate, hover learning,
crash check, the failsafe landing collective and its ground probe, battery states."""

from __future__ import annotations

import itertools
import math

import pytest

from megafc._fc import ffi, lib

G = 9.80665
DT = 0.02  # the slow step


# ---- land detector ----

def land_cfg(acc=0.5, rate_dps=15.0, time_s=0.25):
    c = ffi.new("land_config_t *")
    c.acc_max, c.rate_max, c.time_s = acc, math.radians(rate_dps), time_s
    return c


def test_land_detector_needs_all_conditions_for_the_whole_time():
    c = land_cfg()
    ld = ffi.new("land_t *")
    lib.land_init(ld, False)
    for _ in range(12):  # 0.24 s: not yet
        assert not lib.land_update(ld, 1000.0, 1460.0, 0.1, 0.01, c, DT)
    assert lib.land_update(ld, 1000.0, 1460.0, 0.1, 0.01, c, DT)
    # Landed, a bump does not undo it (only the throttle does).
    assert lib.land_update(ld, 1000.0, 1460.0, 3.0, 1.0, c, DT)
    # Before that, each condition alone breaks it and restarts the time.
    for coll, acc, rate in ((1000.0, -0.8, 0.01), (1000.0, 0.0, math.radians(30))):
        lib.land_init(ld, False)
        for k in range(30):
            bad = k == 10
            lib.land_update(ld, coll, 1460.0, acc if bad else 0.0, rate if bad else 0.0, c, DT)
            if k == 20:
                assert not ld.landed  # 10 steps since the break
        assert ld.landed


def test_land_detector_collective_above_the_floor_is_flying_at_once():
    c = land_cfg()
    ld = ffi.new("land_t *")
    lib.land_init(ld, True)
    assert lib.land_update(ld, 1000.0, 1460.0, 0.0, 0.0, c, DT)
    assert not lib.land_update(ld, 1470.0, 1460.0, 0.0, 0.0, c, DT)  # taking off
    # A collective at hover with a quiet accelerometer is a hover, never "landed".
    for _ in range(500):
        assert not lib.land_update(ld, 1500.0, 1460.0, 0.0, 0.0, c, DT)


# ---- vertical estimate and hover learning ----

def vert_cfg(tau=8.0, hover_tc=10.0, lo=1200.0, hi=1800.0):
    c = ffi.new("vert_config_t *")
    c.inv_tau = 1.0 / tau
    c.inv_hover_tc = 0.0 if hover_tc <= 0 else 1.0 / hover_tc
    c.hover_min_us, c.hover_max_us = lo, hi
    c.cos_level = math.cos(math.radians(5.0))
    return c


LSB = 4096.0 / G  # counts per m/s^2 (+-8 g)
SCALE = ffi.new("float[3]", [1.0 / LSB] * 3)  # body axes = sensor axes here
OFFSET = ffi.new("float[3]", [0.0] * 3)


def vstep(v, acc, cfg, roll=0.0, pitch=0.0, at_rest=False, bias_learn=False, n=5):
    """n samples of the specific force `acc` (m/s^2), then one slow step. The samples are
    dithered by one count so their mean carries the fraction a real, noisy sensor's does."""
    for k in range(n):
        raw = ffi.new("int16_t[3]", [math.floor(x * LSB + (k + 0.5) / n) for x in acc])
        lib.vert_accumulate(v, raw)
    lib.vert_update(v, SCALE, OFFSET, roll, pitch, math.cos(roll) * math.cos(pitch), at_rest,
                    bias_learn, cfg, DT)


def new_vert(seed=1500.0):
    v = ffi.new("vert_t *")
    lib.vert_init(v, seed)
    return v


def test_vertical_bias_learned_at_rest_then_a_climb_integrates():
    cfg = vert_cfg()
    v = new_vert()
    bias = 0.2  # m/s^2 along body z (an accelerometer z offset)
    rest = (0.0, 0.0, -G + bias)
    for _ in range(300):  # 6 s still on the ground
        vstep(v, rest, cfg, at_rest=True)
    assert v.bias == pytest.approx(-bias, abs=0.01) and v.vz == 0.0
    # In the air: 1 m/s^2 up for 1 s, then nothing: vz reads ~1 m/s, then leaks slowly.
    for _ in range(50):
        vstep(v, (0.0, 0.0, -G - 1.0 + bias), cfg)
    assert v.vz == pytest.approx(1.0, abs=0.1)
    for _ in range(50):
        vstep(v, rest, cfg)
    assert 0.8 < v.vz < 1.0  # tau 8 s: 1 s costs ~12 %


def test_vertical_acceleration_projects_on_the_estimated_vertical():
    cfg = vert_cfg()
    v = new_vert()
    roll = math.radians(20.0)
    # Hovering at 20 deg roll: thrust along body z carries the weight, body z reads -g / cos.
    f = (0.0, 0.0, -G / math.cos(roll))
    vstep(v, f, cfg, roll=roll)
    assert v.acc_up == pytest.approx(0.0, abs=0.05)
    vstep(v, (0.0, 0.0, -G / math.cos(roll) * 1.1), cfg, roll=roll)
    assert v.acc_up == pytest.approx(0.1 * G, abs=0.05)


def test_vertical_leak_bounds_a_bias_error():
    cfg = vert_cfg(tau=8.0)
    v = new_vert()
    for _ in range(50 * 120):  # two minutes with a 0.05 m/s^2 error never seen on the ground
        vstep(v, (0.0, 0.0, -G - 0.05), cfg)
    assert v.vz == pytest.approx(0.05 * 8.0, rel=0.05)  # bounded at bias * tau, not 6 m/s


def test_hover_learning_follows_the_collective_in_level_unaccelerated_flight():
    cfg = vert_cfg(hover_tc=10.0)
    v = new_vert(1500.0)
    for _ in range(50 * 10):  # 10 s = one time constant
        assert lib.vert_learn_hover(v, 1560.0, 1.0, True, cfg, DT)
    assert v.hover_us == pytest.approx(1500 + 60 * (1 - math.exp(-1)), abs=1.0)
    h = v.hover_us
    # Not while tilted, not while accelerating, not when told not to (ground, failsafe).
    assert not lib.vert_learn_hover(v, 1700.0, math.cos(math.radians(8)), True, cfg, DT)
    v.acc_up_lpf = 1.0
    assert not lib.vert_learn_hover(v, 1700.0, 1.0, True, cfg, DT)
    v.acc_up_lpf = 0.0
    v.vz = 1.0
    assert not lib.vert_learn_hover(v, 1700.0, 1.0, True, cfg, DT)
    v.vz = 0.0
    assert not lib.vert_learn_hover(v, 1700.0, 1.0, False, cfg, DT)
    assert v.hover_us == h
    # Clamped to the band; HOVER_LEARN off (rate 0) learns nothing.
    for _ in range(50 * 200):
        lib.vert_learn_hover(v, 1990.0, 1.0, True, cfg, DT)
    assert v.hover_us == 1800.0
    off = vert_cfg(hover_tc=0.0)
    assert not lib.vert_learn_hover(v, 1500.0, 1.0, True, off, DT)


# ---- crash check ----

def crash_cfg(angle=30.0, time_s=2.0, inv=0.5):
    c = ffi.new("crash_config_t *")
    c.angle, c.time_s, c.inv_time_s = math.radians(angle), time_s, inv
    return c


def test_crash_check_attitude_error_for_the_time():
    c, k = crash_cfg(), ffi.new("crash_t *")
    lib.crash_init(k)
    err = math.radians(35.0)
    for _ in range(99):  # 1.98 s
        assert lib.crash_update(k, True, 0.0, err, 0.9, c, DT) == lib.CRASH_NONE
    # 2 s (float sums of 0.02 may need one step more)
    got = [lib.crash_update(k, True, 0.0, err, 0.9, c, DT) for _ in range(2)]
    assert lib.CRASH_ATTITUDE in got
    lib.crash_init(k)
    for i in range(300):  # 25 deg (a hard manoeuvre) never; a break restarts the time
        e = math.radians(25.0 if i % 90 == 0 else 35.0 if i < 200 else 10.0)
        assert lib.crash_update(k, True, e, 0.0, 0.9, c, DT) == lib.CRASH_NONE


def test_crash_check_inverted_and_inactive_when_landed():
    c, k = crash_cfg(), ffi.new("crash_t *")
    lib.crash_init(k)
    for _ in range(24):
        assert lib.crash_update(k, True, 0.0, 0.0, -0.5, c, DT) == lib.CRASH_NONE
    got = [lib.crash_update(k, True, 0.0, 0.0, -0.5, c, DT) for _ in range(2)]
    assert lib.CRASH_INVERTED in got
    lib.crash_init(k)
    for _ in range(500):  # on the ground (landed, or the check off): never
        assert lib.crash_update(k, False, 1.0, 1.0, -0.5, c, DT) == lib.CRASH_NONE


# ---- failsafe landing collective ----

def fs_cfg():
    c = ffi.new("fs_config_t *")
    c.guard_s, c.idle_s, c.land_rate, c.vz_p, c.vz_i = 1.0, 0.3, 0.5, 200.0, 100.0
    c.probe_every, c.probe_depth, c.probe_resp, c.sink_us = 0.5, 55.0, 0.5, 0.0
    c.inv_tau, c.thr_min, c.thr_max = 1.0 / 8.0, 1100.0, 1700.0
    return c


def landing(c):
    f = ffi.new("fs_t *")
    lib.fs_init(f)
    i = ffi.new("fs_input_t *")
    i.signal_ok, i.armed, i.bat_crit, i.landed, i.acc_up = False, True, True, False, 0.0
    lib.fs_update(f, i, 0, c)
    assert f.phase == lib.FS_LANDING
    return f


class Air:
    """A point mass under the landing collective: thrust ~ (pulse - 1000)^2, hover at 1500.
    The accelerometer reads the true vertical acceleration; vz is the estimator's leaky speed.
    """

    def __init__(self, hover=1500.0, alt=10.0):
        self.hover, self.alt, self.v, self.est, self.acc = hover, alt, 0.0, 0.0, 0.0

    def step(self, thr, inv_tau):
        a = G * (((thr - 1000.0) / (self.hover - 1000.0)) ** 2 - 1.0) - 0.2 * self.v
        if self.alt <= 0.0 and a < 0.0:
            self.v, a = 0.0, 0.0  # on the ground (the stop is left out: the worst case)
        self.v += a * DT
        self.alt = max(0.0, self.alt + self.v * DT)
        self.acc = a
        self.est += (a - self.est * inv_tau) * DT


def test_landing_descends_at_the_rate_and_probes_are_answered_in_the_air():
    c = fs_cfg()
    f = landing(c)
    air = Air(hover=1510.0)  # the learned hover is 10 us low
    speeds = []
    for k in range(50 * 12):
        lib.fs_landing_step(f, air.est, air.acc, 1500.0, c, DT)
        air.step(f.throttle_us, c.inv_tau)
        if k > 100:
            speeds.append(air.v)
    assert air.alt > 0.0
    mean = sum(speeds) / len(speeds)
    assert -0.65 < mean < -0.4 and min(speeds) > -0.9
    assert f.probes >= 15  # one every FS_PROBE, each answered by a downward acceleration


def test_probe_on_the_ground_keeps_the_collective_below_the_floor():
    c = fs_cfg()
    f = landing(c)
    lows = 0
    for _ in range(50 * 3):  # sitting still: the accelerometer never answers
        lib.fs_landing_step(f, 0.0, 0.0, 1500.0, c, DT)
        lows = lows + 1 if f.throttle_us <= 1500.0 - 40.0 else 0
    assert lows * DT >= 0.3 and f.probes == 0  # the land detector gets its 0.25 s


def test_probe_one_answer_then_silence_is_the_ground():
    """A vehicle floating a millimetre above the ground answers once (it sits down)."""
    c = fs_cfg()
    f = landing(c)
    for _ in range(26):
        lib.fs_landing_step(f, 0.0, 0.0, 1500.0, c, DT)
    assert f.probe_us > 0.0
    lib.fs_landing_step(f, 0.0, -2.0, 1500.0, c, DT)
    for _ in range(20):
        lib.fs_landing_step(f, 0.0, 0.0, 1500.0, c, DT)
    assert f.probe_us > 0.0 and f.probes == 0


# ---- battery ----

def bat_cfg(low=10.5, crit=9.9, hyst=0.3, time_s=1.5, lpf_hz=1.0):
    """The parameters (float) as bat_update takes them: the integer form of bat_config_q."""
    c = ffi.new("bat_config_t *")
    c.scale, c.lpf_hz, c.low_v, c.crit_v, c.hyst_v, c.time_s = 0.0163, lpf_hz, low, crit, hyst, \
        time_s
    q = ffi.new("bat_config_q_t *")
    lib.bat_config_q(q, c)
    return q


def counts(volts):
    return round(volts / 0.0163)


def run_bat(b, volts, seconds, armed=True, cfg=None):
    cfg = cfg or bat_cfg()
    for _ in range(round(seconds / DT)):
        lib.bat_update(b, counts(volts), armed, cfg, round(DT * 1e6))


def new_bat(volts=11.5):
    b = ffi.new("bat_t *")
    lib.bat_init(b)
    run_bat(b, volts, 0.1)
    return b


def test_battery_low_and_critical_debounced_with_hysteresis():
    b = new_bat(11.5)
    run_bat(b, 10.2, 4.0)  # filter settles below BAT_LOW, then 1.5 s more
    assert b.low and not b.crit
    run_bat(b, 10.65, 5.0)  # above BAT_LOW but inside the hysteresis: stays low
    assert b.low
    run_bat(b, 10.9, 5.0)
    assert not b.low
    run_bat(b, 9.6, 6.0)
    assert b.low and b.crit
    run_bat(b, 11.0, 6.0)  # recovers at low throttle in flight: the landing stays committed
    assert b.crit and not b.low
    run_bat(b, 11.0, 2.0, armed=False)
    assert not b.crit


def test_battery_sag_shorter_than_the_time_filter_does_not_flicker():
    b = new_bat(10.8)
    for _ in range(10):  # 1 s punches to 9.0 V every 3 s
        run_bat(b, 9.0, 1.0)
        run_bat(b, 10.8, 2.0)
    assert not b.crit


def test_battery_implausible_reading_in_flight_is_held_and_flagged():
    b = new_bat(11.4)
    run_bat(b, 11.4, 2.0)
    run_bat(b, 0.0, 0.06)
    assert not b.implausible  # shorter than 0.1 s
    run_bat(b, 11.4, 0.5)
    run_bat(b, 0.0, 1.0)
    assert b.implausible and b.volts == pytest.approx(11.4, abs=0.05) and not b.low
    run_bat(b, 0.0, 0.5, armed=False)
    assert not b.implausible  # re-judged on the ground


class FloatBattery:
    """The float form bat_update had before its integer one (filter in volts, timers in s):
    the reference the integer form is held to."""

    def __init__(self, scale=0.0163, lpf_hz=1.0, low=10.5, crit=9.9, hyst=0.3, time_s=1.5):
        self.scale, self.lpf, self.low_v, self.crit_v = scale, lpf_hz, low, crit
        self.hyst, self.time_s = hyst, time_s
        self.volts, self.valid = 0.0, False
        self.low = self.crit = self.implausible = self.under_low = False
        self.timers = {"low": 0.0, "crit": 0.0}
        self.bad_timer = 0.0

    def _level(self, name, state, thr, dt):
        contradicted = self.volts > thr + self.hyst if state else self.volts < thr
        if not contradicted:
            self.timers[name] = 0.0
            return state
        self.timers[name] += dt
        if self.timers[name] >= self.time_s - 1e-9:  # (float sums of dt: exact in us)
            self.timers[name] = 0.0
            return not state
        return state

    def update(self, c, armed, dt):
        v = c * self.scale
        if not self.valid:
            self.volts, self.valid = v, True
        if not armed:
            self.implausible, self.bad_timer = False, 0.0
        elif not self.implausible and self.volts > 1.0:
            bad = v < 0.5 * self.volts or v > 1.5 * self.volts
            self.bad_timer = self.bad_timer + dt if bad else 0.0
            if self.bad_timer >= 0.1 - 1e-9:
                self.implausible = True
            if bad:
                return
        if self.implausible:
            return
        w = 2 * math.pi * self.lpf * dt
        self.volts += w / (1 + w) * (v - self.volts)
        self.under_low = 1.0 < self.volts < self.low_v
        if not self.volts > 1.0:
            self.low = self.crit = False
            self.timers = {"low": 0.0, "crit": 0.0}
            return
        self.low = self._level("low", self.low, self.low_v, dt)
        crit = self._level("crit", self.crit, self.crit_v, dt)
        self.crit = crit or (armed and self.crit)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_integer_battery_matches_the_float_form(seed):
    """ADC counts Q16 and us against the float filter and states: random packs sagging, sense
    leads dropping out, USB power, arming and disarming, periods of 16 to 28 ms. The voltage
    within 1 mV, and every flag the same (the thresholds sit a safe step away from where the
    random walk's filtered value could round either way, checked by the float form itself)."""
    import random

    rnd = random.Random(seed)
    ref = FloatBattery()
    b = ffi.new("bat_t *")
    lib.bat_init(b)
    q = bat_cfg()
    volts, armed, worst, dropout, flips = 11.8, True, 0.0, 0, 0
    for i in range(6000):
        if i % 400 == 0:
            armed = rnd.random() < 0.8
        volts = min(13.0, max(8.5, volts + rnd.gauss(-0.002, 0.05)))
        if dropout == 0 and rnd.random() < 0.006:
            dropout = rnd.randint(1, 12)  # a sense lead off for up to 0.3 s
        dropout = max(0, dropout - 1)
        reading = 0.0 if dropout else (0.5 if rnd.random() < 0.002 else volts)
        before = (ref.low, ref.crit, ref.implausible)
        dt_us = rnd.choice([20000, 20000, 20000, 16000, 24000, 28000])
        c = counts(reading)
        ref.update(c, armed, dt_us * 1e-6)
        lib.bat_update(b, c, armed, q, dt_us)
        worst = max(worst, abs(b.volts - ref.volts))
        got = (b.valid, b.low, b.crit, b.implausible, b.under_low)
        want = (ref.valid, ref.low, ref.crit, ref.implausible, ref.under_low)
        assert got == want, (i, got, want, b.volts, ref.volts)
        flips += before != (ref.low, ref.crit, ref.implausible)
    assert worst < 1e-3 and flips >= 4


def test_compensation_gain_has_no_step_anywhere():
    prev = None
    worst = 0.0
    v = 0.0
    while v < 16.0:
        g = lib.bat_comp_gain(v, 12.4, 9.0, 13.0, 0.5)
        assert 1.0 <= g <= 1.5
        if prev is not None:
            worst = max(worst, abs(g - prev))
        prev, v = g, v + 0.001
    assert worst < 0.002  # 1 mV never moves the gain by more than 0.2 %
    assert lib.bat_comp_gain(10.0, 12.4, 9.0, 13.0, 0.5) == pytest.approx(1.24)
    assert lib.bat_comp_gain(8.4, 12.4, 9.0, 13.0, 0.5) == 1.0  # beyond the taper
    assert lib.bat_comp_gain(8.75, 12.4, 9.0, 13.0, 0.5) == pytest.approx(1 + 0.3778 / 2, 1e-3)


def test_compensation_fades_linearly_after_an_implausible_reading():
    b = new_bat(10.0)
    b.implausible = True
    g = 1.24
    seq = []
    for _ in range(150):
        g = lib.bat_gain_step(b, g, 1.0, 2.0, DT)
        seq.append(g)
    steps = [a - b_ for a, b_ in itertools.pairwise(seq) if a != b_]
    assert seq[-1] == 1.0 and max(steps) <= 0.5 * DT / 2.0 + 1e-6
    assert seq[44] > 1.0  # not a step: 0.24 of gain takes 0.96 s at 0.5 per 2 s
    b.implausible = False
    assert lib.bat_gain_step(b, 1.0, 1.3, 2.0, DT) == pytest.approx(1.3)


def test_battery_compensation_inside_window():
    g = lib.bat_comp_gain(10.0, 12.4, 9.0, 13.0, 0.5)
    assert lib.bat_compensate(1500.0, 1100.0, g) == pytest.approx(1100 + 400 * 1.24)
    assert lib.bat_compensate(1100.0, 1100.0, g) == 1100.0  # idle untouched
    for v in (5.0, 0.0, 16.0, math.nan):
        assert lib.bat_comp_gain(v, 12.4, 9.0, 13.0, 0.5) == 1.0
    assert lib.bat_comp_gain(12.6, 12.4, 9.0, 13.0, 0.5) == 1.0


def test_q14_gain_on_the_bits_equals_the_float_rounding():
    """bat_comp_gain_q14 reads the float's bits: the same as min(max(g, 1), 1.5) * 16384 + 0.5
    truncated (exact in float for gains in [1, 1.5]), for every gain the mixer may get."""
    import random
    import struct

    def f32(x):
        return struct.unpack("<f", struct.pack("<f", x))[0]

    def want(g):
        if not g >= 1.0:  # below 1, NaN
            return 16384
        return int(min(g, 1.5) * 16384 + 0.5)

    rnd = random.Random(7)
    gains = [0.0, -1.0, 0.999, 1.0, 1.5, 1.5000001, 2.0, math.inf, -math.inf, math.nan,
             1.0 + 2**-23, 1.5 - 2**-23, 1.0 + 0.5 / 16384, 1.0 + 1.5 / 16384]
    gains += [rnd.uniform(0.9, 1.6) for _ in range(20000)]
    for g in gains:
        g = f32(g)
        assert lib.bat_comp_gain_q14(g) == want(g), g


def test_q_compensation_equals_its_shift_and_high_word_form():
    """bat_compensate_q (4 d g + 2^15, high word) against the form it replaced,
    ((d g + 2^13) << 2) >> 16, and against round(d g / 2^14): pulses in 1/16 us, gains from 1
    to the 16-bit end."""
    import random

    rnd = random.Random(5)
    cases = [(p, 16000, g) for p in (15999, 16000, 16001, 16000 + 16383, 16000 + 20000)
             for g in (16384, 16385, 20000, 24576, 65535)]
    cases += [(rnd.randint(16000, 36000), rnd.randint(15000, 16000), rnd.randint(16384, 65535))
              for _ in range(20000)]
    for pulse, idle, g in cases:
        if pulse <= idle:
            want = pulse
        else:
            d = min(pulse - idle, 16383)
            want = idle + (((d * g + 8192) << 2) & 0xFFFFFFFF) // 65536
            assert want == idle + (d * g + 8192) // 16384
        assert lib.bat_compensate_q(pulse, idle, g) == want, (pulse, idle, g)
