"""The flash path without a board: avrdude programs an emulated Mega through its stock bootloader.

`megafc flash-emulated` (and `make flash-emulated`) starts `build/sim_hil/megafc_board`, an
ATmega2560 in simavr with the Arduino Mega's stk500v2 bootloader in the boot section, its UART0 on
a pseudo-terminal and a DTR-style reset whenever the port is opened; runs `make flash PORT=<pty>`,
the very avrdude command line a user runs against a real board; then opens the port as a ground
station does and waits for the first HEARTBEAT of the freshly flashed application.

Flash and EEPROM of the emulated board persist in a state folder, so a second run re-flashes a
board that holds the previous image and the parameters saved with it.
"""

from __future__ import annotations

import argparse
import json
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from megafc.hil.harness import BUILD, ROOT, toolchain_missing

BOARD_BIN = BUILD / "sim_hil" / "megafc_board"
STATE = BUILD / "flash-emulated"
BOOTLOADER = Path(
    "/usr/share/arduino/hardware/arduino/avr/bootloaders/stk500v2/stk500boot_v2_mega2560.hex"
)
BOOT_SECTION = 0x3E000
FLASH_SIZE = 256 * 1024


class BoardError(RuntimeError):
    """The emulated board could not be started or did not answer."""


def bootloader_missing() -> str | None:
    """Why the emulated flash path cannot run here, or None."""
    why = toolchain_missing()
    if why:
        return why
    if shutil.which("avrdude") is None:
        return "avrdude not found (install avrdude)"
    if not BOOTLOADER.is_file():
        return f"{BOOTLOADER} not found (install arduino-core-avr)"
    return None


def build_board() -> None:
    """Builds the emulated board (incremental)."""
    subprocess.run(["make", "--no-print-directory", "-s", "-C", str(ROOT), "-f",
                    "firmware/avr.mk", "board"], check=True, stdout=subprocess.PIPE)


class EmulatedMega:
    """A running build/sim_hil/megafc_board process; its serial port is `port`."""

    def __init__(self, state: Path = STATE, speed: float = 1.0) -> None:
        state.mkdir(parents=True, exist_ok=True)
        self.state = state
        self.port = str(state / "ttyMEGA")
        self.log_path = state / "board.log"
        self._log = open(self.log_path, "w")  # closed in stop()
        self.proc = subprocess.Popen(
            [str(BOARD_BIN), "--bootloader", str(BOOTLOADER), "--state", str(state),
             "--pty", self.port, "--speed", str(speed)],
            stdout=subprocess.PIPE, stderr=self._log, text=True,
        )
        assert self.proc.stdout is not None
        self._events: list[str] = []
        for line in self.proc.stdout:
            if line.startswith("ready"):
                break
            self._events.append(line.rstrip())
        else:
            self.stop()
            raise BoardError(f"emulated board did not start: {self.log_path.read_text().strip()}")

    def events(self) -> list[str]:
        """Lines the board printed so far (resets, port events); read after stop()."""
        return self._events

    def stop(self) -> int:
        """Ends the board; it saves flash and EEPROM into the state folder."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            out, _ = self.proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, _ = self.proc.communicate()
        self._events += (out or "").splitlines()
        self._log.close()
        return self.proc.returncode

    def __enter__(self) -> EmulatedMega:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


@dataclass
class FlashResult:
    avrdude_rc: int
    avrdude_verified: bool
    avrdude_seconds: float
    heartbeat: dict[str, int] | None
    heartbeat_seconds: float | None
    avrdude_output: str

    @property
    def ok(self) -> bool:
        return self.avrdude_rc == 0 and self.avrdude_verified and self.heartbeat is not None


def _text(out: bytes | str | None) -> str:
    """A TimeoutExpired's partial output (str with text=True, bytes by its type) as text."""
    return out.decode(errors="replace") if isinstance(out, bytes) else (out or "")


def run_make_flash(port: str, hex_file: Path | None = None, timeout: float = 120.0) -> tuple[
        int, str, float]:
    """`make flash PORT=port` - the user's avrdude command line - and its output."""
    cmd = ["make", "--no-print-directory", "-s", "-C", str(ROOT), "flash", f"PORT={port}"]
    if hex_file is not None:
        cmd.append(f"FLASH_HEX={hex_file}")
    t0 = time.monotonic()
    try:
        p = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=timeout)
        rc, out = p.returncode, p.stdout + p.stderr
    except subprocess.TimeoutExpired as e:
        rc, out = 124, f"{_text(e.stdout)}{_text(e.stderr)}\nmake flash timed out after {timeout} s"
    return rc, out, time.monotonic() - t0


def wait_heartbeat(port: str, timeout: float = 30.0) -> tuple[dict[str, int] | None, float]:
    """Opens the port as a ground station does (which resets the board) and waits for HEARTBEAT."""
    from pymavlink import mavutil

    t0 = time.monotonic()
    conn = mavutil.mavlink_connection(port, baud=115200, source_system=255)
    try:
        msg = conn.wait_heartbeat(timeout=timeout)
    finally:
        conn.close()
    if msg is None:
        return None, time.monotonic() - t0
    hb = {k: int(v) for k, v in msg.to_dict().items() if k != "mavpackettype"}
    hb["sysid"] = msg.get_srcSystem()
    hb["compid"] = msg.get_srcComponent()
    return hb, time.monotonic() - t0


def flash_and_boot(board: EmulatedMega, hex_file: Path | None = None,
                   heartbeat_timeout: float = 30.0) -> FlashResult:
    """Programs the board with `make flash`, then waits for the application's HEARTBEAT."""
    rc, out, secs = run_make_flash(board.port, hex_file)
    verified = "bytes of flash verified" in out
    hb, hb_secs = wait_heartbeat(board.port, heartbeat_timeout)
    return FlashResult(rc, verified, round(secs, 2), hb,
                       None if hb is None else round(hb_secs, 2), out)


def flash_image(state: Path = STATE) -> bytes:
    """The emulated board's flash as last saved (application section and boot section)."""
    return (state / "flash.bin").read_bytes()


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "flash-emulated",
        help="flash an emulated Mega with make flash (stock bootloader) and wait for its HEARTBEAT",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("--hex", type=Path, default=None,
                   help="HEX to program (default: the one make firmware writes)")
    p.add_argument("--state", type=Path, default=STATE,
                   help="folder with the board's flash.bin and eeprom.bin (default: %(default)s)")
    p.add_argument("--erase", action="store_true",
                   help="start from a blank board (erased flash and EEPROM)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_main)


def _main(args: argparse.Namespace) -> int:
    why = bootloader_missing()
    if why:
        print(f"megafc flash-emulated: {why}", file=sys.stderr)
        return 2
    if args.hex is not None and not args.hex.is_file():
        print(f"megafc flash-emulated: no such HEX file: {args.hex}", file=sys.stderr)
        return 2
    build_board()
    if args.erase:
        for name in ("flash.bin", "eeprom.bin"):
            (args.state / name).unlink(missing_ok=True)
    with EmulatedMega(args.state) as board:
        if not args.json:
            print(f"emulated Mega 2560 on {board.port} (stock stk500v2 bootloader at 0x3E000)")
            print(f"make flash PORT={board.port}", flush=True)
        res = flash_and_boot(board, args.hex)
    if args.json:
        d = asdict(res)
        d["ok"] = res.ok
        print(json.dumps(d, indent=2))
    else:
        sys.stdout.write(res.avrdude_output if res.avrdude_rc else "")
        verdict = "verified" if res.avrdude_verified else "NOT verified"
        print(f"avrdude: exit {res.avrdude_rc}, {verdict} in {res.avrdude_seconds} s")
        if res.heartbeat:
            hb = res.heartbeat
            print(f"HEARTBEAT after {res.heartbeat_seconds} s: sysid {hb['sysid']} compid "
                  f"{hb['compid']} type {hb['type']} autopilot {hb['autopilot']} base_mode "
                  f"{hb['base_mode']} system_status {hb['system_status']}")
        else:
            print("no HEARTBEAT from the flashed application")
    return 0 if res.ok else 1
