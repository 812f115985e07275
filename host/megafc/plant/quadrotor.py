"""The quadrotor plant: ESC map, rotors, battery, gusts, rigid body, ground, sensors.

One ``step`` = one fixed plant step (default 1 ms): ESC pulses -> rotor speed commands
(scaled by the battery's terminal voltage, plus actuator noise) -> exact first-order rotor
update with separate up/down time constants (forces use the step-average speed) -> battery
draw -> gust force -> RK4 of the 12 rigid-body states (``rigid_body.rk4_step``) -> ground
contact and crash checks.

Ground: z = 0 is the ground (altitude = -z). Resting on it the vehicle is held level and
still (friction, no sinking, no bounce) until the thrust exceeds the weight. The stop at a
contact is a real specific force the accelerometer feels: its impulse (the speed lost) reaches
the sensor spread over ``CONTACT_TAU`` (landing-gear compliance and the MPU's low-pass filter),
so the integral of what the sensor reads across a landing is the speed change, as on a board. A
contact at a downward speed above ``vehicle.crash_speed``, or a tilt beyond
``vehicle.crash_tilt_deg`` at any time, is a crash: ``crashed``/``crash_reason`` are set and
the state freezes (time runs on).

Randomness: the generator passed in seeds one child stream per noise source (actuators,
gusts, sensors), so a given seed always gives the same flight, however often the sensors are
read.

One implementation per model: the ESC map (``esc.esc_gain``), the battery (``Battery.update``)
and the gusts (``Gust.advance``, once per call) are called from the inner step, not copied
into it; the rotor and rigid-body arithmetic is unrolled here for speed and checked against
the reference functions to 1e-12 by tests/test_plant_reference.py.

Speed (Python 3.11, one core of the development container, ``python3 -m
megafc.plant.bench``, median of 5 runs of 20 simulated seconds, gusts and actuator noise on):
5.6 us per 1 ms step via ``advance(esc, 4)`` (one call per 4 ms firmware tick, ~180x real
time for the plant alone), 6.8-7.4 us per ``step()``; ``rigid_body.rk4_step`` is 3.1 us.
Calling the battery and gust models instead of inlined copies cost 3 % of the step time
(best of 15 alternating runs: 6.17 against 5.99 us).
Sensors are computed only when read: ``sensor_bytes()`` costs about 5 us (250 Hz -> 1.3 ms
per simulated second).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .battery import Battery, cell_ocv, terminal_voltage
from .disturbance import DisturbanceConfig, Gust
from .esc import esc_gain, hover_pulse_for, rotor_step_factors
from .noise import NormalPool, child_generators
from .rigid_body import Mat3, State, rk4_step, rotation_matrix
from .sensors import SensorConfig, adc_counts, ak8963_registers, earth_field_ned, mpu_registers
from .vehicle import Vehicle, hover_rotor_speed, motor_layout

Vec3 = tuple[float, float, float]
Quad = tuple[float, float, float, float]

_NOISE_BATCH = 4000  # actuator noise samples per numpy call (1000 steps of 4 rotors)
CONTACT_TAU = 0.010  # s: a ground contact's deceleration, as the accelerometer sees it
_CONTACT_KEEP = 10.0 * CONTACT_TAU  # s: after this a contact has no effect left


def hover_pulse(vehicle: Vehicle, soc: float = 1.0) -> float:
    """ESC pulse [us] that holds hover speed at state of charge ``soc`` under hover load."""
    omega = hover_rotor_speed(vehicle)
    power = 4.0 * vehicle.drag_coeff * omega ** 3 / vehicle.drive_efficiency
    volt, _ = terminal_voltage(vehicle.cells * cell_ocv(soc), vehicle.r_internal, power,
                               vehicle.avionics_current)
    return hover_pulse_for(omega, volt, vehicle)


class Quadrotor:
    """Simulated quadrotor. Start: on the ground at the origin, level, yaw 0, rotors stopped."""

    def __init__(self, vehicle: Vehicle, rng: np.random.Generator,
                 disturbance: DisturbanceConfig | None = None,
                 sensors: SensorConfig | None = None, dt: float = 0.001) -> None:
        if not 0.0 < dt <= 0.001:
            raise ValueError(f"plant dt must be in (0, 1 ms], got {dt}")
        self.vehicle = vehicle
        self.dt = dt
        self.disturbance = disturbance if disturbance is not None else DisturbanceConfig()
        self.sensor_config = sensors if sensors is not None else SensorConfig()
        act_rng, gust_rng, sensor_rng = child_generators(rng, 3)
        self._act_rng = act_rng
        self._sensor_pool = NormalPool(sensor_rng, batch=1100)
        self._gust = Gust(self.disturbance, gust_rng, dt)
        self._act_sigma = self.disturbance.actuator_noise
        self._act_buf: list[float] = []
        self._act_i = 0
        self._b_ned = earth_field_ned(self.sensor_config.mag)
        self.battery = Battery(vehicle.cells, vehicle.capacity_mah, vehicle.r_internal,
                               vehicle.avionics_current)
        self._precompute()
        self._steps = 0
        self.crash_reason = ""
        self._contacts: list[tuple[float, float]] = []  # (time [s], speed lost [m/s])
        self._sense_t: float | None = None  # time of the last sensor read
        self.set_state()

    # --- setup --------------------------------------------------------------------------
    def _precompute(self) -> None:
        v = self.vehicle
        layout = motor_layout(v)
        b, d, j = v.thrust_coeff, v.drag_coeff, v.rotor_inertia
        # Per-motor gains on Omega^2 (torque / inertia) and on Omega (gyroscopic h_z / inertia).
        self._roll_k = tuple(-y * b / v.ixx for _, y, _ in layout)
        self._pitch_k = tuple(x * b / v.iyy for x, _, _ in layout)
        self._yaw_k = tuple(-s * d / v.izz for _, _, s in layout)  # CW prop -> -d Omega^2
        self._gyro_p = tuple(-s * j / v.ixx for _, _, s in layout)  # p' += -h_z q / Ixx
        self._gyro_q = tuple(s * j / v.iyy for _, _, s in layout)  # q' += +h_z p / Iyy
        self._spins = tuple(s for _, _, s in layout)
        self._up = rotor_step_factors(v.tau_up, self.dt)
        self._down = rotor_step_factors(v.tau_down, self.dt)
        self._rk_consts = ((v.iyy - v.izz) / v.ixx, (v.izz - v.ixx) / v.iyy,
                           (v.ixx - v.iyy) / v.izz, v.linear_drag / v.mass)
        self._cos_crash_tilt = math.cos(math.radians(v.crash_tilt_deg))
        self._tilt_precheck = math.acos(math.sqrt(max(0.0, self._cos_crash_tilt)))

    def set_state(self, pos: Vec3 = (0.0, 0.0, 0.0), vel: Vec3 = (0.0, 0.0, 0.0),
                  euler: Vec3 = (0.0, 0.0, 0.0), rates: Vec3 = (0.0, 0.0, 0.0),
                  rotor_speeds: Quad = (0.0, 0.0, 0.0, 0.0)) -> None:
        """Place the vehicle. At or below z = 0 it rests on the ground, level and still."""
        if pos[2] >= 0.0:
            self._s: State = (pos[0], pos[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, euler[2],
                              0.0, 0.0, 0.0)
            self.on_ground = True
        else:
            self._s = (*pos, *vel, *euler, *rates)
            self.on_ground = False
        self._w: Quad = (rotor_speeds[0], rotor_speeds[1], rotor_speeds[2], rotor_speeds[3])
        self._cmd: Quad = self._w
        self.crashed = False
        self.crash_reason = ""
        # Fault-scenario hooks: the downward speed [m/s] and plant time [s] of the latest
        # ground contact (a hard landing included), None before the first.
        self.touchdown_speed: float | None = None
        self.touchdown_time: float | None = None

    def hold(self, euler: Vec3, rates: Vec3, steps: int = 4) -> None:
        """Held in a hand (scenario/handheld.py): placed at this attitude turning at these body
        rates, still in space; the accelerometer feels the hand holding it up (as on the
        ground), rotors stopped. Time runs on by `steps` plant steps without the dynamics."""
        self._s = (self._s[0], self._s[1], -1.0, 0.0, 0.0, 0.0, *euler, *rates)
        self.on_ground = True
        self._w = (0.0, 0.0, 0.0, 0.0)
        self._cmd = self._w
        self._steps += steps

    def rest_at(self, euler: Vec3) -> None:
        """Put the vehicle down at rest in any attitude (held or propped up by a person, as in an
        accelerometer calibration): no motion, the accelerometer feels the ground's push. It
        stays there while the motors are too weak to lift it."""
        self._s = (self._s[0], self._s[1], 0.0, 0.0, 0.0, 0.0, *euler, 0.0, 0.0, 0.0)
        self.on_ground = True
        self.crashed = False
        self.crash_reason = ""

    # --- stepping -----------------------------------------------------------------------
    def step(self, esc_us: Sequence[float]) -> None:
        """Advance one plant step with ESC pulse widths [us] for M1..M4."""
        self.advance(esc_us, 1)

    def advance(self, esc_us: Sequence[float], n: int) -> None:
        """Advance ``n`` plant steps holding the pulses (e.g. 4 steps per 4 ms firmware tick)."""
        v = self.vehicle
        g = [esc_gain(pulse, v) for pulse in esc_us]
        self._run(g[0], g[1], g[2], g[3], True, n)

    def command_rotor_speeds(self, omega_cmd: Sequence[float], n: int = 1) -> None:
        """Advance ``n`` steps commanding rotor speeds [rad/s] directly (bypasses the ESC map
        and the battery's effect on it; for tests and model identification)."""
        self._run(omega_cmd[0], omega_cmd[1], omega_cmd[2], omega_cmd[3], False, n)

    def _run(self, g1: float, g2: float, g3: float, g4: float, by_voltage: bool, n: int
             ) -> None:
        if self.crashed:
            self._steps += n
            return
        dt = self.dt
        v = self.vehicle
        rk = rk4_step
        kc = self._rk_consts
        grav = v.gravity
        minv = 1.0 / v.mass
        bm = v.thrust_coeff * minv
        kp = v.drag_coeff / v.drive_efficiency  # electrical W per (rad/s)^3
        rx1, rx2, rx3, rx4 = self._roll_k
        ry1, ry2, ry3, ry4 = self._pitch_k
        rz1, rz2, rz3, rz4 = self._yaw_k
        gp1, gp2, gp3, gp4 = self._gyro_p
        gq1, gq2, gq3, gq4 = self._gyro_q
        a_up, m_up = self._up
        a_dn, m_dn = self._down
        bat = self.battery
        bat_update = bat.update
        volt = bat.voltage
        gust = self._gust
        forces = gust.advance(n) if gust.active else None
        fgx, fgy, fgz = gust.force
        sigma = self._act_sigma
        buf, bi = self._act_buf, self._act_i
        nbuf = len(buf)
        crash_speed = v.crash_speed
        cos_tilt = self._cos_crash_tilt
        tilt_pre = self._tilt_precheck
        cos = math.cos
        s = self._s
        w1, w2, w3, w4 = self._w
        on_ground = self.on_ground
        c1 = c2 = c3 = c4 = 0.0
        done = 0
        while done < n:
            done += 1
            # ESC: esc_speed_command = esc_gain(pulse) * supply voltage (the gain is per tick).
            if by_voltage:
                c1, c2, c3 = g1 * volt, g2 * volt, g3 * volt
                c4 = g4 * volt
            else:
                c1, c2, c3 = g1, g2, g3
                c4 = g4
            if sigma > 0.0:
                if bi + 4 > nbuf:
                    buf = (sigma * self._act_rng.standard_normal(_NOISE_BATCH)).tolist()
                    bi, nbuf = 0, _NOISE_BATCH
                # A stopped motor does not jitter; a spinning one never goes negative.
                # (conditional expressions: a builtin max() call per rotor costs more here)
                if c1 > 0.0:
                    c1 += buf[bi]
                    c1 = c1 if c1 > 0.0 else 0.0
                if c2 > 0.0:
                    c2 += buf[bi + 1]
                    c2 = c2 if c2 > 0.0 else 0.0
                if c3 > 0.0:
                    c3 += buf[bi + 2]
                    c3 = c3 if c3 > 0.0 else 0.0
                if c4 > 0.0:
                    c4 += buf[bi + 3]
                    c4 = c4 if c4 > 0.0 else 0.0
                bi += 4
            # Rotors: exact first-order step; m* = mean speed over the step for the forces.
            d = w1 - c1
            if d > 0.0:
                w1, m1 = c1 + d * a_dn, c1 + d * m_dn
            else:
                w1, m1 = c1 + d * a_up, c1 + d * m_up
            d = w2 - c2
            if d > 0.0:
                w2, m2 = c2 + d * a_dn, c2 + d * m_dn
            else:
                w2, m2 = c2 + d * a_up, c2 + d * m_up
            d = w3 - c3
            if d > 0.0:
                w3, m3 = c3 + d * a_dn, c3 + d * m_dn
            else:
                w3, m3 = c3 + d * a_up, c3 + d * m_up
            d = w4 - c4
            if d > 0.0:
                w4, m4 = c4 + d * a_dn, c4 + d * m_dn
            else:
                w4, m4 = c4 + d * a_up, c4 + d * m_up
            q1, q2, q3 = m1 * m1, m2 * m2, m3 * m3
            q4 = m4 * m4
            # Battery: motor power d Omega^3 / efficiency; V sags with I R, emf with charge.
            volt = bat_update(kp * (q1 * m1 + q2 * m2 + q3 * m3 + q4 * m4), dt)
            if forces is not None:  # gusts: the force of this step (Gust.advance)
                fgx, fgy, fgz = forces[done - 1]
            at = bm * (q1 + q2 + q3 + q4)
            az = grav + fgz * minv
            if on_ground:
                if at <= az:
                    continue  # resting: the ground carries the rest of the weight
                on_ground = False
            s = rk(s, (at, fgx * minv, fgy * minv, az,
                       rx1 * q1 + rx2 * q2 + rx3 * q3 + rx4 * q4,
                       ry1 * q1 + ry2 * q2 + ry3 * q3 + ry4 * q4,
                       rz1 * q1 + rz2 * q2 + rz3 * q3 + rz4 * q4,
                       gp1 * m1 + gp2 * m2 + gp3 * m3 + gp4 * m4,
                       gq1 * m1 + gq2 * m2 + gq3 * m3 + gq4 * m4), kc, dt)
            if s[2] > 0.0:  # touched the ground during this step
                self.touchdown_speed = s[5]
                self.touchdown_time = (self._steps + done) * dt
                if s[5] > crash_speed:
                    self._crash(s, f"hard landing at {s[5]:.2f} m/s "
                                   f"(limit {crash_speed:.2f} m/s)", on_ground=True)
                    break
                self._contacts.append(((self._steps + done) * dt, s[5]))
                s = (s[0], s[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, s[8], 0.0, 0.0, 0.0)
                on_ground = True
                continue
            # cos(roll) cos(pitch) < cos(limit) needs one angle beyond tilt_pre: skip the cosines.
            if (abs(s[6]) > tilt_pre or abs(s[7]) > tilt_pre) and \
                    cos(s[6]) * cos(s[7]) < cos_tilt:
                tilt = math.degrees(math.acos(max(-1.0, min(1.0, cos(s[6]) * cos(s[7])))))
                self._crash(s, f"tilt {tilt:.0f} deg beyond {v.crash_tilt_deg:.0f} deg",
                            on_ground=False)
                break
            if s[8] > math.pi or s[8] < -math.pi:  # keep yaw in [-pi, pi)
                s = (*s[:8], (s[8] + math.pi) % (2.0 * math.pi) - math.pi, *s[9:])
        self._steps += n
        self._act_buf, self._act_i = buf, bi
        if self.crashed:
            return
        self._s = s
        self._w = (w1, w2, w3, w4)
        self._cmd = (c1, c2, c3, c4)
        self.on_ground = on_ground

    def _crash(self, s: State, reason: str, on_ground: bool) -> None:
        """Freeze: keep where it ended up, stop everything moving."""
        z = 0.0 if on_ground else s[2]
        self._s = (s[0], s[1], z, 0.0, 0.0, 0.0, s[6], s[7], s[8], 0.0, 0.0, 0.0)
        self._w = (0.0, 0.0, 0.0, 0.0)
        self._cmd = self._w
        self.on_ground = on_ground
        self.crashed = True
        self.crash_reason = reason

    # --- true state ---------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._steps * self.dt

    @property
    def state(self) -> State:
        """All 12 states: x, y, z, vx, vy, vz, roll, pitch, yaw, p, q, r."""
        return self._s

    @property
    def pos(self) -> Vec3:
        return self._s[0], self._s[1], self._s[2]

    @property
    def altitude(self) -> float:
        return -self._s[2]

    @property
    def vel(self) -> Vec3:
        return self._s[3], self._s[4], self._s[5]

    @property
    def euler(self) -> Vec3:
        return self._s[6], self._s[7], self._s[8]

    @property
    def rates(self) -> Vec3:
        return self._s[9], self._s[10], self._s[11]

    @property
    def rotor_speeds(self) -> Quad:
        return self._w

    @property
    def rotor_commands(self) -> Quad:
        """Last commanded speeds (after voltage scaling and actuator noise)."""
        return self._cmd

    @property
    def rotor_momentum_speed(self) -> float:
        """Omega_r = sum(CW) - sum(CCW) rotor speeds [rad/s]; h_z = J_TP * Omega_r."""
        return sum(s * w for s, w in zip(self._spins, self._w, strict=True))

    @property
    def battery_voltage(self) -> float:
        return self.battery.voltage

    @property
    def battery_current(self) -> float:
        return self.battery.current

    @property
    def charge_used_mah(self) -> float:
        return self.battery.charge_used_mah

    @property
    def gust_force(self) -> Vec3:
        f = self._gust.force
        return f[0], f[1], f[2]

    # --- helpers ------------------------------------------------------------------------
    def hover_rotor_speed(self) -> float:
        return hover_rotor_speed(self.vehicle)

    def hover_pulse_us(self, soc: float | None = None) -> float:
        """Pulse that holds hover at ``soc`` (default: the pack's present charge)."""
        return hover_pulse(self.vehicle, self.battery.soc if soc is None else soc)

    # --- sensors ------------------------------------------------------------------------
    def specific_force_body(self) -> Vec3:
        """True a - g in body axes [m/s^2] (what an ideal accelerometer measures)."""
        return self._specific_force(rotation_matrix(*self._s[6:9]))

    def _specific_force(self, rm: Mat3) -> Vec3:
        v = self.vehicle
        if self.on_ground or self.crashed:
            # Resting: the ground's push cancels gravity, the sensor feels -g (world up).
            return (-v.gravity * rm[2][0], -v.gravity * rm[2][1], -v.gravity * rm[2][2])
        vx, vy, vz = self._s[3:6]
        w1, w2, w3, w4 = self._w
        minv = 1.0 / v.mass
        thrust = v.thrust_coeff * (w1 * w1 + w2 * w2 + w3 * w3 + w4 * w4) * minv
        fg = self._gust.force
        c = v.linear_drag
        ex, ey, ez = (fg[0] - c * vx) * minv, (fg[1] - c * vy) * minv, (fg[2] - c * vz) * minv
        return (rm[0][0] * ex + rm[1][0] * ey + rm[2][0] * ez,
                rm[0][1] * ex + rm[1][1] * ey + rm[2][1] * ez,
                rm[0][2] * ex + rm[1][2] * ey + rm[2][2] * ez - thrust)

    def _contact_accel(self, t1: float) -> float:
        """Mean upward deceleration [m/s^2] of recent ground contacts over the sensor's last
        sample period (up to t1): each contact's speed loss as (dv / tau) exp(-(t - tc) / tau),
        integrated exactly over the period, so consecutive reads add up to dv."""
        t0 = self._sense_t if self._sense_t is not None and self._sense_t < t1 else t1 - 0.004
        self._sense_t = t1
        self._contacts = [c for c in self._contacts if t1 - c[0] < _CONTACT_KEEP]
        total = 0.0
        for tc, dv in self._contacts:
            lo = t0 if t0 > tc else tc
            if t1 <= lo:
                continue
            total += dv * (math.exp(-(lo - tc) / CONTACT_TAU) - math.exp(-(t1 - tc) / CONTACT_TAU))
        return total / (t1 - t0)

    def magnetic_field_body(self) -> Vec3:
        """Earth's field in body axes [uT]."""
        return _transpose_times(rotation_matrix(*self._s[6:9]), self._b_ned)

    def sensor_bytes(self, mag: bool = True) -> tuple[bytes, bytes | None, int]:
        """(MPU 0x3B..0x48 14 bytes, AK8963 0x03..0x09 7 bytes, battery ADC counts) now.

        ``mag=False`` skips the magnetometer (None): the AK8963 samples at 100 Hz, slower than
        the 250 Hz loop, so callers ask for it only when the chip would have a new sample."""
        cfg = self.sensor_config
        noise = self._sensor_pool.take(11)
        rm = rotation_matrix(*self._s[6:9])  # shared by accelerometer and magnetometer
        force = self._specific_force(rm)
        if self._contacts:  # a landing's stop: specific force along world up (NED -z)
            up = self._contact_accel(self.time)
            force = (force[0] - up * rm[2][0], force[1] - up * rm[2][1],
                     force[2] - up * rm[2][2])
        else:
            self._sense_t = self.time
        mpu = mpu_registers(force, self._s[9:12], cfg.imu, noise[0:7])
        mag_regs = (ak8963_registers(_transpose_times(rm, self._b_ned), cfg.mag, noise[7:10])
                    if mag else None)
        adc = adc_counts(self.battery.voltage, cfg.adc, noise[10])
        return mpu, mag_regs, adc


def _transpose_times(rm: Mat3, v: Vec3) -> Vec3:
    """R^T v: world vector in body axes."""
    return (rm[0][0] * v[0] + rm[1][0] * v[1] + rm[2][0] * v[2],
            rm[0][1] * v[0] + rm[1][1] * v[1] + rm[2][1] * v[2],
            rm[0][2] * v[0] + rm[1][2] * v[1] + rm[2][2] * v[2])


Plant = Quadrotor
