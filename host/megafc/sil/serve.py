"""megafc sil --serve tcp:127.0.0.1:5760: a simulated vehicle whose UART is a TCP port.

Like ArduPilot's SITL on its first serial port: the plant and the native firmware run in the
lockstep of scenario.lockstep (1 kHz RK4 under the 250 Hz loop), the firmware's UART rings are
drained and filled at 115200 baud (46 bytes per 4 ms tick each way, so link timing is the
board's), and every frame the firmware sends goes to every client. Any MAVLink client can
connect: MAVProxy (mavproxy.py --master=tcp:127.0.0.1:5760), QGroundControl (TCP link, or
UDP auto-connect with --out udp:127.0.0.1:14550, as sim_vehicle.py --out), the megafc tools.

Clients share the serial line fairly: each has its own bounded queue of whole frames, and the
line takes one frame from each client in turn, so a client that floods waits behind its own
frames while the others' get through. A TCP client whose queue is full is not read until it
drains (TCP then slows the sender down); a UDP peer's excess frames are dropped and counted.
A client that cannot take the firmware's output is dropped. accept() failures (out of file
descriptors) refuse that connection and the server goes on.

Simulator truth: the plant's true state goes out, outside the serial line's budget, from a
separate component (SIM_COMPID, MAV_COMP_ID_USER1) at 10 Hz: SIMSTATE (true attitude, body
accelerations and rates, position as latitude/longitude around a fixed home, as ArduPilot's
SITL sends it), LOCAL_POSITION_NED, GLOBAL_POSITION_INT and VFR_HUD (altitude, climb, speed),
so a ground station can show a flying vehicle. The firmware (component 1) has no position
estimate: everything from SIM_COMPID is the simulator's truth, never the board's estimate, and
each new client is told so in a STATUSTEXT from that component.

The sticks: by default (--pilot idle) throttle low and centred sticks, so the vehicle waits on
the ground to be armed by command; --pilot scenario flies the --scenario script once, from the
first MAVLink frame a client sends (a ground station's first HEARTBEAT; a port probe does not
count; --start-now: from the start), then holds the sticks idle. A client's
RC_CHANNELS_OVERRIDE replaces the sticks (channels 1-5 = roll, pitch, throttle, yaw, aux; 0
and 65535 mean "no change"; MAVProxy's rc 3 1500) or MANUAL_CONTROL (QGroundControl's joystick:
x, y, r +-1000 and z 0..1000 become 1000..2000 us) replaces the sticks until no override has
arrived for one second. The override is taken
off the wire here, in the simulated receiver's place: the firmware sees the pulses, never the
message.

--pilot accelcal rests the disarmed vehicle in each position the six-position accelerometer
calibration asks for (megafc.sil.placer). A reboot command (PREFLIGHT_REBOOT_SHUTDOWN) boots the
flight core again with the EEPROM kept, as the board's watchdog reset does; the server's
start-up set-up (level calibration, frame, --param values) is saved to the EEPROM once the
first calibration ends, so it survives that reboot like a configured board's would.

Pacing: --realtime (the default) runs at wall-clock speed, --speedup X at X times it.
"""

from __future__ import annotations

import argparse
import collections
import math
import os
import selectors
import socket
import sys
import time
from collections.abc import Callable
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from megafc._fc import lib
from megafc.link.frames import Framer, msgid
from megafc.link.uart import BaudPacer
from megafc.plant import ImuConfig, Quadrotor, SensorConfig, get_preset
from megafc.scenario.lockstep import TICK_US, Lockstep
from megafc.scenario.runner import prepare_backend
from megafc.sil.backend import SilBackend
from megafc.sil.rc import CENTRE

OVERRIDE_HOLD_US = 1_000_000
CLIENT_BACKLOG_MAX = 64 * 1024  # bytes of output queued for a slow client before it is dropped
CLIENT_QUEUE_MAX = 4096  # bytes of whole frames queued per client towards the firmware
TRUTH_PERIOD_US = 100_000  # simulator truth at 10 Hz
SIM_COMPID = mavlink2.MAV_COMP_ID_USER1
HOME = (-35.3632621, 149.1652374, 584.0)  # lat, lon [deg], alt MSL [m]: ArduPilot SITL's home
EARTH_RADIUS_M = 6378137.0
TICK_S = TICK_US * 1e-6

Log = Callable[[str], None]


def _host_port(url: str, kinds: tuple[str, ...], form: str, lowest: int = 1) -> tuple[str, int]:
    kind, _, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if kind not in kinds or not host or not port.isdigit() or not lowest <= int(port) < 65536:
        raise ValueError(f"expected {form}, got {url!r}")
    return host, int(port)


def parse_tcp_url(url: str) -> tuple[str, int]:
    return _host_port(url, ("tcp", "tcpin"), "tcp:HOST:PORT", lowest=0)  # 0: any free port


def parse_udp_url(url: str) -> tuple[str, int]:
    return _host_port(url, ("udp", "udpout"), "udp:HOST:PORT")


class SimVehicle:
    """Plant + native firmware + receiver, one step() per 4 ms tick."""

    def __init__(self, preset: str = "thesis", seed: int = 1, imu: str = "mpu9250",
                 params: dict[str, float] | None = None, baud: int = 115200,
                 pilot: Any = None, backend: Any = None, mag: Any = None,
                 hand: Any = None) -> None:
        vehicle = get_preset(preset)
        rng = np.random.default_rng(seed)
        sensors = SensorConfig(imu=ImuConfig(model=imu))
        if mag is not None:  # another magnetometer distortion (megafc.scenario.handheld)
            sensors = SensorConfig(imu=sensors.imu, mag=mag)
        self.hand = hand  # turns the disarmed vehicle by hand instead of flying it
        self.plant = Quadrotor(vehicle, rng, sensors=sensors)
        # the native build, or another backend with the same link calls (megafc hil --serve)
        self.backend = backend if backend is not None else SilBackend()
        self.sticks = prepare_backend(self.backend, imu, sensors, vehicle.frame, params or {})
        self.lock = Lockstep(self.plant, self.backend)
        if hand is not None:
            self.lock.mover = hand.move
        self.pilot = pilot
        self.pilot_t0_us: int | None = None  # when the pilot started (None: not yet)
        self.override: list[int] = list(CENTRE)
        self.override_until_us = -1
        self._sniff = mavlink2.MAVLink(None)
        self._sniff.robust_parsing = True
        self._reboots = 0
        self._setup_saved = False
        self.log: Any = None

    @property
    def t_us(self) -> int:
        return self.lock.t_us

    def start_pilot(self) -> None:
        if self.pilot is not None and self.pilot_t0_us is None:
            self.pilot_t0_us = self.t_us

    def take_override(self, frame: bytes) -> None:
        """A client's frame on its way to the firmware: RC_CHANNELS_OVERRIDE (MAVProxy's rc
        command) or MANUAL_CONTROL (QGroundControl's joystick) moves the sticks."""
        if msgid(frame) not in (mavlink2.MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE,
                                mavlink2.MAVLINK_MSG_ID_MANUAL_CONTROL):
            return
        # The same rule as the firmware's command gate (telemetry/mav_auth.c): with
        # MAV_GCS_SYSID set, only that ground station's override moves the sticks.
        gcs = int(self.backend.param("MAV_GCS_SYSID"))
        for m in self._sniff.parse_buffer(frame) or []:
            if gcs and m.get_srcSystem() != gcs:
                continue
            if m.get_type() == "RC_CHANNELS_OVERRIDE":
                raw = (m.chan1_raw, m.chan2_raw, m.chan3_raw, m.chan4_raw, m.chan5_raw)
                for i, v in enumerate(raw):
                    if 0 < v < 65535:
                        self.override[i] = int(v)
                self.override_until_us = self.t_us + OVERRIDE_HOLD_US
            elif m.get_type() == "MANUAL_CONTROL":
                # x forward (nose down), y right, z thrust 0..1000, r yaw right; +-1000 = full
                self.override[0] = _stick(1500 + m.y // 2)
                self.override[1] = _stick(1500 + m.x // 2)
                self.override[2] = _stick(1000 + m.z)
                self.override[3] = _stick(1500 + m.r // 2)
                self.override_until_us = self.t_us + OVERRIDE_HOLD_US

    @property
    def overridden(self) -> bool:
        return self.t_us < self.override_until_us

    def _sticks(self, t_us: int) -> tuple[float, ...]:
        if t_us < self.override_until_us:
            return tuple(self.override)
        pilot = self.pilot
        if pilot is not None and self.pilot_t0_us is not None and not pilot.done:
            p = self.plant
            return tuple(pilot.sticks((t_us - self.pilot_t0_us) * 1e-6, p.altitude, -p.vel[2],
                                      p.on_ground, TICK_S))
        return CENTRE

    def step(self) -> None:
        self.lock.step(self._sticks)

    def after_tick(self, out: bytes) -> None:
        """Setup-command side effects: placement, the first EEPROM save, reboots."""
        watch = getattr(self.pilot, "watch", None)  # the firmware's bytes of this tick
        if watch is not None:
            watch(out, self.t_us * 1e-6)
            self.pilot.place(self.plant, self.t_us * 1e-6)
        fw = getattr(self.backend, "fw", None)  # the native build only (not megafc hil --serve)
        if fw is None:
            return
        if not self._setup_saved and not fw.state.calibrating:
            self._setup_saved = True
            lib.param_save(self.t_us & 0xFFFFFFFF)  # the firmware clock (its save rate limit)
        if fw.hal.reboots != self._reboots:
            self._reboots = fw.hal.reboots
            fw.boot(self.t_us)  # fc_init: parameters from the EEPROM, gyro calibration
            if self.log is not None:
                self.log("firmware rebooted (PREFLIGHT_REBOOT_SHUTDOWN)")


class Peer:
    """One client: its frames towards the firmware, and (TCP) its output backlog."""

    def __init__(self, name: str, sock: socket.socket, addr: Any = None) -> None:
        self.name = name
        self.sock = sock
        self.addr = addr  # UDP: where its output goes
        self.framer = Framer(check=True)
        self.queue: collections.deque[bytes] = collections.deque()
        self.queued = 0
        self.backlog = bytearray()
        self.paused = False
        self.dropped = 0

    @property
    def udp(self) -> bool:
        return self.addr is not None

    def take(self, data: bytes, vehicle: SimVehicle) -> None:
        for frame in self.framer.feed(data):
            if self.udp and self.queued + len(frame) > CLIENT_QUEUE_MAX:
                self.dropped += 1  # UDP cannot be slowed down: the excess goes
                continue
            vehicle.take_override(frame)
            self.queue.append(frame)
            self.queued += len(frame)


class Server:
    """TCP listener and UDP outputs; whole frames both ways, one fair serial line."""

    def __init__(self, host: str, port: int, outs: list[tuple[str, int]], log: Log,
                 baud: int = 115200) -> None:
        self.log = log
        self.sel = selectors.DefaultSelector()
        self.lsock = socket.create_server((host, port), reuse_port=False)
        self.lsock.setblocking(False)
        self.sel.register(self.lsock, selectors.EVENT_READ)
        self.address = self.lsock.getsockname()
        self.peers: list[Peer] = []
        self.up = BaudPacer(baud)
        self.down = BaudPacer(baud)
        self._fw_out = Framer()
        self._frame = b""  # the frame on the serial line now, and its bytes still to go
        self._turn = 0
        self._refused_log_at = -1e9
        self.refused = 0
        self.clients_seen = 0
        for host_out, port_out in outs:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.setblocking(False)
            s.bind(("", 0))
            peer = Peer(f"udp:{host_out}:{port_out}", s, (host_out, port_out))
            self.peers.append(peer)
            self.sel.register(s, selectors.EVENT_READ, peer)

    # ---- input ----
    def poll(self, vehicle: SimVehicle) -> None:
        for key, _ in self.sel.select(timeout=0):
            if key.fileobj is self.lsock:
                self._accept(vehicle)
                continue
            peer: Peer = key.data
            try:
                if peer.udp:
                    data, _src = peer.sock.recvfrom(65536)
                else:  # never more than its queue can take: nothing of a TCP client is dropped
                    data = peer.sock.recv(max(1, CLIENT_QUEUE_MAX - peer.queued))
            except (BlockingIOError, InterruptedError):
                continue
            except OSError:
                if peer.udp:
                    continue  # e.g. ICMP port unreachable: the GCS is not listening yet
                data = b""
            if not data and not peer.udp:
                self.drop(peer, "disconnected")
                continue
            peer.take(data, vehicle)
            if peer.queue and vehicle.pilot is not None and vehicle.pilot_t0_us is None:
                vehicle.start_pilot()
                self.log(f"pilot: {peer.name} is the first client to speak: flying the scenario")
            if not peer.udp and peer.queued >= CLIENT_QUEUE_MAX - 300:
                self.sel.unregister(peer.sock)  # throttled: TCP slows the sender down
                peer.paused = True

    def _accept(self, vehicle: SimVehicle) -> None:
        try:
            conn, addr = self.lsock.accept()
        except (BlockingIOError, InterruptedError):
            return
        except OSError as e:  # EMFILE, ENFILE, ENOBUFS...: this connection is refused
            self.refused += 1
            now = time.monotonic()
            if now - self._refused_log_at > 1.0:
                self._refused_log_at = now
                self.log(f"connection refused: {e.strerror or e} ({self.refused} so far)")
            if e.errno in (24, 23):  # EMFILE, ENFILE: the backlog stays readable, wait a bit
                time.sleep(0.001)
            return
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        peer = Peer(f"{addr[0]}:{addr[1]}", conn)
        self.peers.append(peer)
        self.sel.register(conn, selectors.EVENT_READ, peer)
        self.clients_seen += 1
        self.log(f"client connected: {peer.name}")
        peer.backlog += truth_notice(vehicle)

    # ---- the serial line towards the firmware ----
    def uplink(self, vehicle: SimVehicle) -> None:
        budget = self.up.allow()
        backend = vehicle.backend
        while budget > 0:
            if not self._frame:
                frame = self._next_frame()
                if frame is None:
                    return
                self._frame = frame
            chunk = self._frame[:budget]
            n = backend.uart_rx(chunk)
            self._frame = self._frame[n:]
            budget -= n
            if n < len(chunk):
                return  # the firmware's receive ring is full: the rest waits a tick

    def _next_frame(self) -> bytes | None:
        peers = self.peers
        for k in range(len(peers)):
            peer = peers[(self._turn + k) % len(peers)]
            if peer.queue:
                self._turn = (self._turn + k + 1) % len(peers)
                frame = peer.queue.popleft()
                peer.queued -= len(frame)
                if peer.paused and peer.queued < CLIENT_QUEUE_MAX // 2:
                    peer.paused = False
                    self.sel.register(peer.sock, selectors.EVENT_READ, peer)
                return frame
        return None

    # ---- output ----
    def downlink(self, vehicle: SimVehicle, extra: bytes = b"") -> None:
        data = vehicle.backend.uart_tx(self.down.allow())
        vehicle.after_tick(data)
        frames = self._fw_out.feed(data) if data else []
        out = b"".join(frames) + extra
        if out:
            self.broadcast(out)

    def broadcast(self, data: bytes) -> None:
        for peer in list(self.peers):
            if peer.udp:
                try:
                    peer.sock.sendto(bytes(peer.backlog) + data, peer.addr)
                except OSError:
                    pass  # nobody listening there (yet): UDP does not care
                peer.backlog.clear()  # (the truth notice, sent once)
                continue
            peer.backlog += data
            try:
                sent = peer.sock.send(peer.backlog)
                del peer.backlog[:sent]
            except (BlockingIOError, InterruptedError):
                pass
            except OSError:
                self.drop(peer, "disconnected")
                continue
            if len(peer.backlog) > CLIENT_BACKLOG_MAX:
                self.drop(peer, "too slow to take the link's output: dropped")

    def drop(self, peer: Peer, why: str) -> None:
        if not peer.paused:
            self.sel.unregister(peer.sock)
        self.peers.remove(peer)
        peer.sock.close()
        self.log(f"client {peer.name} {why}")
        if self._turn >= max(1, len(self.peers)):
            self._turn = 0

    def close(self) -> None:
        for peer in self.peers:
            peer.sock.close()
        self.lsock.close()


class Truth:
    """The simulator component's encoder: the plant's true state as MAVLink frames."""

    def __init__(self) -> None:
        self.mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=SIM_COMPID)
        self.next_us = 0

    def frames(self, vehicle: SimVehicle) -> bytes:
        t_us = vehicle.t_us
        if t_us < self.next_us:
            return b""
        self.next_us = t_us + TRUTH_PERIOD_US
        self.mav.srcSystem = int(vehicle.backend.param("MAV_SYSID"))
        p = vehicle.plant
        x, y, z = p.pos
        vx, vy, vz = p.vel
        roll, pitch, yaw = p.euler
        ax, ay, az = p.specific_force_body()
        gx, gy, gz = p.rates
        lat0 = math.radians(HOME[0])
        lat = HOME[0] + math.degrees(x / EARTH_RADIUS_M)
        lon = HOME[1] + math.degrees(y / (EARTH_RADIUS_M * math.cos(lat0)))
        ms = t_us // 1000 & 0xFFFFFFFF
        heading = math.degrees(yaw) % 360.0
        esc = vehicle.lock.esc
        throttle = max(0.0, min(100.0, (sum(esc) / 4.0 - 1000.0) / 10.0))
        m = self.mav
        msgs = (
            m.simstate_encode(roll, pitch, yaw, ax, ay, az, gx, gy, gz,
                              int(lat * 1e7), int(lon * 1e7)),
            m.local_position_ned_encode(ms, x, y, z, vx, vy, vz),
            m.global_position_int_encode(ms, int(lat * 1e7), int(lon * 1e7),
                                         int((HOME[2] - z) * 1000), int(-z * 1000),
                                         _cm(vx), _cm(vy), _cm(vz), int(heading * 100) % 36000),
            m.vfr_hud_encode(math.hypot(vx, vy), math.hypot(vx, vy), int(heading),
                             int(throttle), -z, -vz),
        )
        return b"".join(bytes(msg.pack(m)) for msg in msgs)


def _stick(us: int) -> int:
    return max(1000, min(2000, int(us)))


def _cm(v: float) -> int:
    return max(-32768, min(32767, int(v * 100)))


def truth_notice(vehicle: SimVehicle) -> bytes:
    m = mavlink2.MAVLink(None, srcSystem=int(vehicle.backend.param("MAV_SYSID")),
                         srcComponent=SIM_COMPID)
    text = f"SIM truth on compid {SIM_COMPID}, not the board's"  # STATUSTEXT holds 50
    msg = m.statustext_encode(mavlink2.MAV_SEVERITY_INFO, text.encode())
    return bytes(msg.pack(m))


def run_server(url: str, vehicle: SimVehicle, speed: float | None, duration: float | None,
               quiet: bool = False, outs: list[str] | None = None) -> int:
    """speed: multiple of real time (None = as fast as possible)."""
    host, port = parse_tcp_url(url)
    name = getattr(vehicle.backend, "name", "sil")

    def log(msg: str) -> None:
        if not quiet:
            print(f"[{name} {vehicle.t_us * 1e-6:8.2f} s] {msg}", file=sys.stderr, flush=True)

    server = Server(host, port, [parse_udp_url(u) for u in outs or []], log)
    for peer in server.peers:
        peer.backlog += truth_notice(vehicle)
    vehicle.log = log
    log(f"serving MAVLink on tcp:{server.address[0]}:{server.address[1]}"
        f"{''.join(f', {p.name}' for p in server.peers)} "
        f"({'max speed' if speed is None else f'{speed:g}x real time'})")
    if vehicle.pilot is not None and vehicle.pilot_t0_us is None:
        log("pilot: waiting for the first client before flying the scenario")
    truth = Truth()
    wall0 = time.monotonic()
    sim0 = vehicle.t_us
    try:
        while duration is None or (vehicle.t_us - sim0) * 1e-6 < duration:
            server.poll(vehicle)
            server.uplink(vehicle)
            vehicle.step()
            server.downlink(vehicle, truth.frames(vehicle))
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


def serve_main(args: argparse.Namespace, backend: Any = None) -> int:
    """Entry from `megafc sil --serve URL` (megafc.sil.cli) and, with the HIL backend, from
    `megafc hil --serve URL` (megafc.hil.cli)."""
    cmd = f"megafc {getattr(backend, 'name', 'sil')}"
    try:
        from megafc.scenario import handheld

        vehicle = SimVehicle(preset=args.preset, seed=args.seed, imu=args.imu,
                             params=dict(args.param), backend=backend,
                             **handheld.serve_options(args))
    except ValueError as e:
        print(f"{cmd}: {e}", file=sys.stderr)
        return 2
    if args.pilot == "accelcal":
        from megafc.sil.placer import AccelCalPlacer

        vehicle.pilot = AccelCalPlacer()
        vehicle.start_pilot()  # it rests the vehicle from the start, whoever connects
    elif args.pilot == "scenario":
        from megafc.scenario import scenarios
        from megafc.scenario.pilot import Pilot

        scen = scenarios.build(args.scenario, args.duration)
        vehicle.pilot = Pilot(scen.script, vehicle.sticks,
                              hover_guess_us=vehicle.plant.hover_pulse_us())
        if args.start_now:
            vehicle.start_pilot()
    speed: float | None = 1.0
    if args.speedup is not None:
        speed = args.speedup if args.speedup > 0 else None  # --speedup 0: as fast as possible
    try:
        return run_server(args.serve, vehicle, speed, None, quiet=args.quiet, outs=args.out)
    except ValueError as e:
        print(f"{cmd} --serve: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"{cmd}: cannot serve on {args.serve}: {e.strerror or e}", file=sys.stderr)
        return 2
