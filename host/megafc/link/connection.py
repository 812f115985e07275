"""One MAVLink connection helper for the board, the SIL and the HIL.

URL forms: `/dev/ttyACM0[,BAUD]` (default 115200; also `COM3[,BAUD]`), `tcp:HOST:PORT`,
`udpin:HOST:PORT` (listen), `udpout:HOST:PORT` (send). `Connection.open()` waits for the first
HEARTBEAT of an autopilot (compid 1, sysid != 0) before it sends anything: opening the Mega's USB
port resets the board (DTR), and bytes sent into its bootloader are lost.

A pulled USB cable makes pymavlink's reads raise (serial or OS errors that its own
`autoreconnect` does not cover): `recv()` then closes the port, says so on the log stream,
reopens it every half second and resumes after the next HEARTBEAT. Bad frames (CRC or framing)
and lost frames (gaps in the vehicle's sequence numbers) are counted in `stats`.

Signing: with a key (`load_signing_key`: a file of 32 raw bytes, or a passphrase hashed with
SHA-256 as MAVProxy does) every frame sent is signed (MAVLink 2 message signing, timestamp from
the clock, link id 0). The board's telemetry is unsigned by design (README, Security), so
unsigned frames from it are accepted.
"""

from __future__ import annotations

import hashlib
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink: speak MAVLink 2 from the start

from pymavlink import mavutil

from megafc.link.tlog import TlogWriter

DEFAULT_BAUD = 115200
GCS_SYSID = 255
GCS_COMPID = 190  # MAV_COMP_ID_MISSIONPLANNER: what ground stations use
DIALECT = "ardupilotmega"  # a superset of the firmware's dialect (common + mag-cal)


class LinkError(RuntimeError):
    """The link could not be opened, or no vehicle answered in time."""


SIGNING_KEY_LEN = 32


def passphrase_key(passphrase: str) -> bytes:
    """MAVProxy's `signing setup PASSPHRASE`: the key is SHA-256 of the passphrase."""
    return hashlib.sha256(passphrase.encode("ascii")).digest()


def load_signing_key(path: Path | str) -> bytes:
    """A key file: exactly 32 bytes is the raw key; anything else is a passphrase (one line,
    trailing newline ignored), hashed with SHA-256 like MAVProxy."""
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise LinkError(f"cannot read signing key {path}: {e}") from e
    if len(data) == SIGNING_KEY_LEN:
        return data
    text = data.decode("ascii", errors="strict").strip("\r\n") if data.isascii() else ""
    if not text:
        raise LinkError(f"{path}: neither 32 raw key bytes nor an ASCII passphrase")
    return passphrase_key(text)


def _allow_unsigned(_mav: Any, _msgid: int) -> bool:
    return True  # the board signs none of its telemetry (README, Security)


@dataclass
class LinkStats:
    received: int = 0      # good frames from the vehicle
    bad_frames: int = 0    # frames that failed CRC or framing
    lost: int = 0          # frames missing from the vehicle's sequence
    reconnects: int = 0
    by_type: dict[str, int] = field(default_factory=dict)

    @property
    def loss_percent(self) -> float:
        total = self.received + self.lost
        return 100.0 * self.lost / total if total else 0.0

    def as_dict(self) -> dict[str, object]:
        return {"received": self.received, "bad_frames": self.bad_frames, "lost": self.lost,
                "loss_percent": round(self.loss_percent, 2), "reconnects": self.reconnects}


def parse_url(url: str) -> tuple[str, int, bool]:
    """(device for pymavlink, baud, is_serial)."""
    if url.startswith(("tcp:", "udpin:", "udpout:", "udp:", "tcpin:")):
        return url, DEFAULT_BAUD, False
    device, _, baud = url.partition(",")
    if not device:
        raise LinkError(f"bad connection URL {url!r}")
    try:
        b = int(baud) if baud else DEFAULT_BAUD
    except ValueError as e:
        raise LinkError(f"bad baud rate in {url!r}") from e
    return device, b, True


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


class Connection:
    """A MAVLink link to one vehicle (the first autopilot heard)."""

    def __init__(self, url: str, *, tlog: Path | str | None = None,
                 log: Callable[[str], None] | None = _stderr,
                 source_system: int = GCS_SYSID, source_component: int = GCS_COMPID,
                 signing_key: bytes | None = None) -> None:
        self.url = url
        self.signing_key = signing_key
        self.device, self.baud, self.serial = parse_url(url)
        self.source_system = source_system
        self.source_component = source_component
        self.log = log or (lambda _msg: None)
        self.stats = LinkStats()
        self.master: Any = None
        self.target_system = 0
        self.target_component = 1
        self.last_heartbeat: Any = None
        self._tlog = TlogWriter(tlog) if tlog else None
        self._last_seq: dict[tuple[int, int], int] = {}
        self._bad_base = 0

    # ---- opening ----
    def _connect(self) -> None:
        kwargs: dict[str, Any] = {"source_system": self.source_system,
                                  "source_component": self.source_component,
                                  "dialect": DIALECT, "robust_parsing": True}
        if self.serial:
            kwargs["baud"] = self.baud
        else:
            kwargs["autoreconnect"] = True
        self.master = mavutil.mavlink_connection(self.device, **kwargs)
        self._bad_base = 0
        if self.signing_key is not None:
            self.sign_with(self.signing_key)

    def sign_with(self, key: bytes | None) -> None:
        """Sign everything sent from now on with key (None: stop signing)."""
        self.signing_key = key
        if key is None:
            self.master.disable_signing()
            return
        if len(key) != SIGNING_KEY_LEN:
            raise LinkError("a signing key has 32 bytes")
        self.master.setup_signing(key, sign_outgoing=True,
                                  allow_unsigned_callback=_allow_unsigned)

    def open(self, timeout: float = 10.0) -> Connection:
        """Connect and wait for the vehicle's first HEARTBEAT."""
        try:
            self._connect()
        except Exception as e:  # pymavlink raises plain exceptions for bad devices
            raise LinkError(f"cannot open {self.url}: {e}") from e
        if self.wait_heartbeat(timeout) is None:
            self.close()
            raise LinkError(f"no HEARTBEAT from a vehicle on {self.url} within {timeout:g} s")
        return self

    def wait_heartbeat(self, timeout: float) -> Any:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.recv(timeout=min(0.5, max(0.01, end - time.monotonic())), _reopen=False)
            if m is not None and self._is_vehicle_heartbeat(m):
                return m
        return None

    def _is_vehicle_heartbeat(self, m: Any) -> bool:
        return (m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1
                and m.get_srcSystem() != 0 and m.type != mavutil.mavlink.MAV_TYPE_GCS)

    def close(self) -> None:
        if self.master is not None:
            try:
                self.master.close()
            except OSError:
                pass
            self.master = None
        if self._tlog is not None:
            self._tlog.close()

    def __enter__(self) -> Connection:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- receiving ----
    def recv(self, timeout: float = 0.1, _reopen: bool = True) -> Any:
        """The next message from the vehicle (or any sender before it is known), or None."""
        end = time.monotonic() + timeout
        while True:
            try:
                m = self.master.recv_match(blocking=True, timeout=max(0.0, end - time.monotonic()))
            except OSError as e:
                # pyserial's SerialException is an OSError: the device node went away.
                if not self.serial or not _reopen:
                    raise LinkError(f"link {self.url} failed: {e}") from e
                self._reopen(e)
                return None
            self._count_bad()
            if m is None:
                return None
            if m.get_type() == "BAD_DATA":
                if time.monotonic() >= end:
                    return None
                continue
            self._account(m)
            return m

    def _count_bad(self) -> None:
        mav = getattr(self.master, "mav", None)
        if mav is None:
            return
        bad = int(getattr(mav, "total_receive_errors", 0))
        if bad > self._bad_base:
            self.stats.bad_frames += bad - self._bad_base
            self._bad_base = bad

    def _account(self, m: Any) -> None:
        key = (m.get_srcSystem(), m.get_srcComponent())
        seq = m.get_seq()
        last = self._last_seq.get(key)
        if last is not None:
            gap = (seq - last - 1) & 0xFF
            if gap < 128:
                self.stats.lost += gap
        self._last_seq[key] = seq
        if self._is_vehicle_heartbeat(m):
            if not self.target_system:
                self.target_system = m.get_srcSystem()
                self.target_component = m.get_srcComponent()
            self.last_heartbeat = m
        if key[0] == self.target_system or not self.target_system:
            self.stats.received += 1
            t = m.get_type()
            self.stats.by_type[t] = self.stats.by_type.get(t, 0) + 1
        if self._tlog is not None:
            self._tlog.write(m.get_msgbuf())

    def _reopen(self, err: BaseException) -> None:
        self.log(f"link lost ({err.__class__.__name__}: {err}); reopening {self.device}")
        try:
            self.master.close()
        except (OSError, AttributeError, TypeError):
            pass
        t0 = time.monotonic()
        while True:
            time.sleep(0.5)
            try:
                self._connect()
            except Exception:  # the device node is not back yet
                continue
            break
        self.stats.reconnects += 1
        self._last_seq.clear()
        hb = self.wait_heartbeat(30.0)
        state = "vehicle heard" if hb is not None else "no HEARTBEAT yet"
        self.log(f"link back: {self.device} reopened after {time.monotonic() - t0:.1f} s, {state}")

    # ---- sending ----
    @property
    def mav(self) -> Any:
        """pymavlink's encoder: conn.mav.command_long_send(...)."""
        return self.master.mav

    def send(self, msg: Any) -> None:
        self.master.mav.send(msg)
        if self._tlog is not None:
            self._tlog.write(msg.get_msgbuf())

    def command_long(self, command: int, *params: float, timeout: float = 2.0,
                     retries: int = 2) -> tuple[Any, list[str]]:
        """Sends a COMMAND_LONG and waits for its COMMAND_ACK (retrying on silence).
        Returns (ack or None, status texts heard meanwhile)."""
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        texts: list[str] = []
        for attempt in range(retries + 1):
            self.send(self.mav.command_long_encode(self.target_system, self.target_component,
                                                   command, attempt, *p[:7]))
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                m = self.recv(timeout=end - time.monotonic())
                if m is None:
                    continue
                if m.get_type() == "STATUSTEXT":
                    texts.append(m.text)
                elif m.get_type() == "COMMAND_ACK" and m.command == command:
                    # refusal texts follow the ACK within a tick or two
                    tail = time.monotonic() + 0.3
                    while time.monotonic() < tail:
                        t = self.recv(timeout=tail - time.monotonic())
                        if t is not None and t.get_type() == "STATUSTEXT":
                            texts.append(t.text)
                    return m, texts
        return None, texts


def result_name(result: int) -> str:
    e = mavutil.mavlink.enums["MAV_RESULT"].get(result)
    return e.name.removeprefix("MAV_RESULT_") if e is not None else str(result)


def connect(url: str, timeout: float = 10.0, tlog: Path | str | None = None,
            log: Callable[[str], None] | None = _stderr,
            signing_key: bytes | None = None) -> Connection:
    return Connection(url, tlog=tlog, log=log, signing_key=signing_key).open(timeout)


def progress(stream: TextIO, text: str) -> None:
    if stream.isatty():
        print(f"\r{text}\033[K", end="", file=stream, flush=True)
