"""One MAVLink connection helper for the board, the SIL and the HIL.

URL forms: `/dev/ttyACM0[,BAUD]` (default 115200; also `COM3[,BAUD]`), `tcp:HOST:PORT`,
`udpin:HOST:PORT` (listen), `udpout:HOST:PORT` (send). `Connection.open()` waits for the first
HEARTBEAT of an autopilot (compid 1, sysid != 0) before it sends anything: opening the Mega's USB
port resets the board (DTR), and bytes sent into its bootloader are lost.

A pulled USB cable makes pymavlink's reads raise (serial or OS errors that its own
`autoreconnect` does not cover), and a TCP peer that goes away (a SIL server restart) ends the
stream: `recv()` then closes the link, says so on the log stream, tries to reopen it every half
second (returning None meanwhile, so callers keep drawing and keep their deadlines) and counts a
reconnect at the next vehicle HEARTBEAT; nothing is sent in between (opening the Mega's port
resets it). A UDP link has no connection to lose: silence of more than `SILENT_S` is said, and
so is the vehicle's return. `status` says the same in a few words for a live screen. Bad frames
(CRC or framing) and lost frames (gaps in the vehicle's sequence numbers) are counted in `stats`.

Signing: with a key (`load_signing_key`: a file of 32 raw bytes, or a passphrase hashed with
SHA-256 as MAVProxy does) every frame sent is signed (MAVLink 2 message signing, timestamp from
the clock, link id 0). The board's telemetry is unsigned by design (README, Security), so
unsigned frames from it are accepted. The key is set on every (re)opened link.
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
GCS_COMPID = mavutil.mavlink.MAV_COMP_ID_MISSIONPLANNER  # what ground stations use
DIALECT = "ardupilotmega"  # a superset of the firmware's dialect (common + mag-cal)
REOPEN_PERIOD_S = 0.5
SILENT_S = 3.0


class _LinkDown(Exception):
    """The TCP peer closed or reset the connection (raised from pymavlink's EOF hooks, which
    would otherwise print to stdout and spin)."""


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
        self._down_since: float | None = None  # link closed, being reopened
        self._next_try = 0.0
        self._awaiting_hb = False  # reopened, vehicle not heard yet: send nothing
        self._last_rx = time.monotonic()
        self._silent = False
        self.on_reconnect: Callable[[], None] | None = None  # e.g. ask for the streams again

    # ---- opening ----
    def _connect(self) -> None:
        kwargs: dict[str, Any] = {"source_system": self.source_system,
                                  "source_component": self.source_component,
                                  "dialect": DIALECT, "robust_parsing": True}
        if self.serial:
            kwargs["baud"] = self.baud
        elif self.device.startswith("tcp:"):
            kwargs["retries"] = 0  # one attempt, no "sleeping" prints: recv() retries
        master = mavutil.mavlink_connection(self.device, **kwargs)
        if self.device.startswith("tcp:"):
            master.handle_eof = master.handle_disconnect = _raise_down
        self.master = master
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
            if self._down_since is not None:
                self._try_reopen(end)
                if self._down_since is not None:
                    return None
            try:
                m = self.master.recv_match(blocking=True, timeout=max(0.0, end - time.monotonic()))
            except (OSError, _LinkDown) as e:
                # pyserial's SerialException is an OSError: the device node went away.
                if not _reopen:
                    raise LinkError(f"link {self.url} failed: {_describe(e)}") from e
                self._lost(e)
                continue
            self._count_bad()
            if m is None:
                self._check_silence()
                return None
            if m.get_type() == "BAD_DATA":
                if time.monotonic() >= end:
                    return None
                continue
            self._account(m)
            return m

    @property
    def status(self) -> str:
        """The link in a few words, for a live screen."""
        now = time.monotonic()
        if self._down_since is not None:
            return f"LOST {now - self._down_since:.0f} s, reconnecting"
        if self._awaiting_hb:
            return "reopened, waiting for HEARTBEAT"
        if self._silent:
            return f"SILENT {now - self._last_rx:.0f} s"
        return "up"

    def _lost(self, err: BaseException) -> None:
        self.log(f"link lost ({_describe(err)}); reopening {self.device}")
        try:
            self.master.close()
        except (OSError, AttributeError, TypeError):
            pass
        self._down_since = time.monotonic()
        self._next_try = self._down_since + REOPEN_PERIOD_S

    def _try_reopen(self, end: float) -> None:
        now = time.monotonic()
        if now < self._next_try:
            time.sleep(max(0.0, min(end, self._next_try) - now))
            if time.monotonic() < self._next_try:
                return
        self._next_try = time.monotonic() + REOPEN_PERIOD_S
        try:
            self._connect()
        except Exception:  # the device node or the server is not back yet
            return
        self._awaiting_hb = True
        self._reopened_after = time.monotonic() - (self._down_since or 0.0)
        self._down_since = None
        self._last_seq.clear()

    def _check_silence(self) -> None:
        if not self._silent and self.target_system and \
                time.monotonic() - self._last_rx > SILENT_S:
            self._silent = True
            self.log(f"link silent for {SILENT_S:g} s on {self.url}; waiting for the vehicle")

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
        self._last_rx = time.monotonic()
        if self._silent:
            self._silent = False
            self.log(f"link back: the vehicle is heard again on {self.url}")
        if self._is_vehicle_heartbeat(m):
            if not self.target_system:
                self.target_system = m.get_srcSystem()
                self.target_component = m.get_srcComponent()
            self.last_heartbeat = m
            if self._awaiting_hb:
                self._awaiting_hb = False
                self.stats.reconnects += 1
                self.log(f"link back: {self.device} reopened after {self._reopened_after:.1f} s,"
                         f" vehicle heard")
                if self.on_reconnect is not None:
                    self.on_reconnect()
        if key[0] == self.target_system or not self.target_system:
            self.stats.received += 1
            t = m.get_type()
            self.stats.by_type[t] = self.stats.by_type.get(t, 0) + 1
        if self._tlog is not None:
            self._tlog.write(m.get_msgbuf())

    # ---- sending ----
    @property
    def mav(self) -> Any:
        """pymavlink's encoder: conn.mav.command_long_send(...)."""
        return self.master.mav

    def send(self, msg: Any) -> None:
        if self._down_since is not None or self._awaiting_hb:
            return  # nothing into a closed link or a board that is still starting
        try:
            self.master.mav.send(msg)
        except (OSError, _LinkDown) as e:  # the peer went away while we wrote
            self._lost(e)
            return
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


def _raise_down() -> None:
    raise _LinkDown("connection closed by the peer")


def _describe(err: BaseException) -> str:
    return f"{err.__class__.__name__}: {err}" if not isinstance(err, _LinkDown) else str(err)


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
