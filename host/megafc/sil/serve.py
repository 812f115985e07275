"""`megafc sil --serve tcp:127.0.0.1:5760`: a simulated vehicle whose UART is a TCP port.

Like ArduPilot's SITL on its first serial port: the plant and the native firmware run in
lockstep (1 kHz RK4 under the 250 Hz loop), the firmware's UART rings are drained and filled at
115200 baud (46 bytes per 4 ms tick each way, so link timing is the board's), and every byte the
firmware sends goes to every connected client. Any MAVLink client can connect: MAVProxy
(`mavproxy.py --master=tcp:127.0.0.1:5760`), QGroundControl (TCP link), the megafc tools.

The sticks: by default (`--pilot idle`) throttle low and centred sticks, so the vehicle waits on
the ground to be armed by command; `--pilot scenario` flies the `--scenario` script once and then
holds the sticks idle. A client's RC_CHANNELS_OVERRIDE replaces the sticks (channels 1-5 =
roll, pitch, throttle, yaw, aux; 0 and 65535 mean "no change") until no override has arrived for
one second. The override is taken off the wire here, in the simulated receiver's place: the
firmware sees the pulses, never the message.

`--pilot accelcal` rests the disarmed vehicle in each position the six-position accelerometer
calibration asks for (megafc.sil.placer). A reboot command (PREFLIGHT_REBOOT_SHUTDOWN) boots the
flight core again with the EEPROM kept, as the board's watchdog reset does; the server's
start-up set-up (level calibration, frame, --param values) is saved to the EEPROM once the
first calibration ends, so it survives that reboot like a configured board's would.

Pacing: `--realtime` (the default) runs at wall-clock speed, `--speedup X` at X times it.
"""

from __future__ import annotations

import argparse
import os
import selectors
import socket
import sys
import time
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from megafc._fc import lib
from megafc.link.uart import BaudPacer
from megafc.plant import ImuConfig, Quadrotor, SensorConfig, get_preset
from megafc.scenario.runner import MAG_PERIOD_US, prepare_backend
from megafc.sil.backend import SilBackend
from megafc.sil.rc import CENTRE

TICK_US = 4000
PLANT_STEPS_PER_TICK = 4
OVERRIDE_HOLD_US = 1_000_000
CLIENT_BACKLOG_MAX = 64 * 1024  # bytes queued for a slow client before it is dropped


def parse_tcp_url(url: str) -> tuple[str, int]:
    kind, _, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if kind not in ("tcp", "tcpin") or not host or not port.isdigit():
        raise ValueError(f"expected tcp:HOST:PORT, got {url!r}")
    return host, int(port)


class SimVehicle:
    """Plant + native firmware + receiver + UART pacing, one `step()` per 4 ms tick."""

    def __init__(self, preset: str = "thesis", seed: int = 1, imu: str = "mpu9250",
                 params: dict[str, float] | None = None, baud: int = 115200,
                 pilot: Any = None, mag: Any = None, hand: Any = None) -> None:
        vehicle = get_preset(preset)
        rng = np.random.default_rng(seed)
        sensors = SensorConfig(imu=ImuConfig(model=imu))
        if mag is not None:  # another magnetometer distortion (megafc.scenario.handheld)
            sensors = SensorConfig(imu=sensors.imu, mag=mag)
        self.hand = hand  # turns the disarmed vehicle by hand instead of flying it
        self.plant = Quadrotor(vehicle, rng, sensors=sensors)
        self.backend = SilBackend()
        self.sticks = prepare_backend(self.backend, imu, sensors, vehicle.frame, params or {})
        self.pilot = pilot
        self.up = BaudPacer(baud)
        self.down = BaudPacer(baud)
        self.to_fw = bytearray()
        self.t_us = 0
        self.esc: tuple[int, int, int, int] = (1000, 1000, 1000, 1000)
        self._next_mag_us = 0
        self.override: list[int] = list(CENTRE)
        self.override_until_us = -1
        self._sniff = mavlink2.MAVLink(None)
        self._sniff.robust_parsing = True
        self._reboots = 0
        self._setup_saved = False
        self.log: Any = None

    # ---- link ----
    def feed(self, data: bytes) -> None:
        """Bytes from a client towards the firmware's UART (queued, then paced)."""
        self.to_fw += data
        for m in self._sniff.parse_buffer(data) or []:
            if m.get_type() == "RC_CHANNELS_OVERRIDE":
                self._apply_override(m)

    def _apply_override(self, m: Any) -> None:
        # The same rule as the firmware's command gate (telemetry/mav_auth.c): with
        # MAV_GCS_SYSID set, only that ground station's override moves the sticks.
        gcs = int(self.backend.param("MAV_GCS_SYSID"))
        if gcs and m.get_srcSystem() != gcs:
            return
        raw = (m.chan1_raw, m.chan2_raw, m.chan3_raw, m.chan4_raw, m.chan5_raw)
        for i, v in enumerate(raw):
            if 0 < v < 65535:
                self.override[i] = int(v)
        self.override_until_us = self.t_us + OVERRIDE_HOLD_US

    @property
    def overridden(self) -> bool:
        return self.t_us < self.override_until_us

    # ---- one tick ----
    def step(self) -> bytes:
        """Advance 4 ms; returns the bytes the firmware's UART sent in that time."""
        if self.hand is not None:
            self.hand.move(self.plant, (self.t_us + TICK_US) * 1e-6)
        else:
            self.plant.advance(self.esc, PLANT_STEPS_PER_TICK)
        self.t_us += TICK_US
        if self.overridden:
            sticks: tuple[float, ...] = tuple(self.override)
        elif self.pilot is not None and not self.pilot.done:
            p = self.plant
            sticks = self.pilot.sticks(self.t_us * 1e-6, p.altitude, -p.vel[2], p.on_ground,
                                       TICK_US * 1e-6)
        else:
            sticks = CENTRE
        new_mag = self.t_us >= self._next_mag_us
        if new_mag:
            self._next_mag_us += MAG_PERIOD_US
        mpu, mag, adc = self.plant.sensor_bytes(mag=new_mag)
        k = self.up.allow()
        if self.to_fw and k:
            chunk = bytes(self.to_fw[:k])
            del self.to_fw[:k]
            self.backend.uart_rx(chunk)
        self.esc = self.backend.tick(self.t_us, mpu, mag, adc, sticks)
        out = self.backend.uart_tx(self.down.allow())
        self._after_tick(out)
        return out

    def _after_tick(self, out: bytes) -> None:
        """Setup-command side effects: placement, the first EEPROM save, reboots."""
        watch = getattr(self.pilot, "watch", None)
        if watch is not None:
            watch(out, self.t_us * 1e-6)
            self.pilot.place(self.plant, self.t_us * 1e-6)
        fw = self.backend.fw
        if fw is None:
            return
        if not self._setup_saved and not fw.state.calibrating:
            self._setup_saved = True
            lib.param_save()
        if fw.hal.reboots != self._reboots:
            self._reboots = fw.hal.reboots
            fw.boot(self.t_us)  # fc_init: parameters from the EEPROM, gyro calibration
            if self.log is not None:
                self.log("firmware rebooted (PREFLIGHT_REBOOT_SHUTDOWN)")


class Server:
    """TCP listener; every client gets the firmware's bytes and may send to it."""

    def __init__(self, host: str, port: int) -> None:
        self.sel = selectors.DefaultSelector()
        self.lsock = socket.create_server((host, port), reuse_port=False)
        self.lsock.setblocking(False)
        self.sel.register(self.lsock, selectors.EVENT_READ)
        self.clients: dict[socket.socket, bytearray] = {}
        self.address = self.lsock.getsockname()

    def poll(self, vehicle: SimVehicle, log: Any) -> None:
        for key, _ in self.sel.select(timeout=0):
            sock = key.fileobj
            if sock is self.lsock:
                conn, addr = self.lsock.accept()
                conn.setblocking(False)
                conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                self.sel.register(conn, selectors.EVENT_READ)
                self.clients[conn] = bytearray()
                log(f"client connected: {addr[0]}:{addr[1]}")
                continue
            assert isinstance(sock, socket.socket)
            try:
                data = sock.recv(4096)
            except (BlockingIOError, InterruptedError):
                continue
            except OSError:
                data = b""
            if not data:
                self.drop(sock, log)
                continue
            vehicle.feed(data)

    def broadcast(self, data: bytes, log: Any) -> None:
        for sock, backlog in list(self.clients.items()):
            backlog += data
            if not backlog:
                continue
            try:
                sent = sock.send(backlog)
                del backlog[:sent]
            except (BlockingIOError, InterruptedError):
                pass
            except OSError:
                self.drop(sock, log)
                continue
            if len(backlog) > CLIENT_BACKLOG_MAX:
                log("client too slow: dropped")
                self.drop(sock, log)

    def drop(self, sock: socket.socket, log: Any) -> None:
        self.sel.unregister(sock)
        self.clients.pop(sock, None)
        sock.close()
        log("client disconnected")

    def close(self) -> None:
        for sock in list(self.clients):
            sock.close()
        self.lsock.close()


def run_server(url: str, vehicle: SimVehicle, speed: float | None, duration: float | None,
               quiet: bool = False) -> int:
    """speed: multiple of real time (None = as fast as possible)."""
    host, port = parse_tcp_url(url)

    def log(msg: str) -> None:
        if not quiet:
            print(f"[sil {vehicle.t_us * 1e-6:8.2f} s] {msg}", file=sys.stderr, flush=True)

    server = Server(host, port)
    vehicle.log = log
    log(f"serving MAVLink on tcp:{server.address[0]}:{server.address[1]} "
        f"({'max speed' if speed is None else f'{speed:g}x real time'})")
    wall0 = time.monotonic()
    sim0 = vehicle.t_us
    try:
        while duration is None or (vehicle.t_us - sim0) * 1e-6 < duration:
            server.poll(vehicle, log)
            out = vehicle.step()
            server.broadcast(out, log)
            if vehicle.plant.crashed:
                log(f"vehicle crashed: {vehicle.plant.crash_reason}; resetting the plant")
                vehicle.plant.set_state()
            if speed is not None:
                ahead = (vehicle.t_us - sim0) * 1e-6 / speed - (time.monotonic() - wall0)
                if ahead > 0.002:
                    time.sleep(ahead)
    except KeyboardInterrupt:
        log("stopped")
    finally:
        server.close()
    return 0


def serve_main(args: argparse.Namespace) -> int:
    """Entry from `megafc sil --serve URL` (megafc.sil.cli)."""
    try:
        from megafc.scenario import handheld

        vehicle = SimVehicle(preset=args.preset, seed=args.seed, imu=args.imu,
                             params=dict(args.param), **handheld.serve_options(args))
    except ValueError as e:
        print(f"megafc sil: {e}", file=sys.stderr)
        return 2
    if getattr(args, "pilot", "idle") == "accelcal":
        from megafc.sil.placer import AccelCalPlacer

        vehicle.pilot = AccelCalPlacer()
    elif getattr(args, "pilot", "idle") == "scenario":
        from megafc.scenario import scenarios
        from megafc.scenario.pilot import Pilot

        scen = scenarios.build(args.scenario, args.duration)
        vehicle.pilot = Pilot(scen.script, vehicle.sticks,
                              hover_guess_us=vehicle.plant.hover_pulse_us())
    speed: float | None = 1.0
    if args.speedup is not None:
        speed = args.speedup if args.speedup > 0 else None  # --speedup 0: as fast as possible
    try:
        return run_server(args.serve, vehicle, speed, None, quiet=args.quiet)
    except (ValueError, OSError) as e:
        print(f"megafc sil --serve: {e}", file=sys.stderr)
        return 2
