"""Client of build/sim_hil/megafc_hil, the simavr harness (protocol: sim_hil/README.md).

Used by tests/test_avr_*.py, megafc.hil.bench and the HIL backend. The client switches the
harness to binary framing at start: every text command travels in a frame, and a lockstep
driver exchanges one `tick` frame pair per 4 ms loop tick.
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]  # host/megafc/hil/harness.py -> repo
BUILD = ROOT / "build"
ELF = BUILD / "avr" / "megafc.elf"
HIL_BIN = BUILD / "sim_hil" / "megafc_hil"
BUSY_ELF = BUILD / "sim_hil" / "busy_loop.elf"
LAYOUT = BUILD / "sim_hil" / "fc_layout.txt"
CYCLES_PER_US = 16
FRAME_CYCLES = 64000
RAMEND = 0x21FF  # ATmega2560: 8 KB of SRAM from 0x200


def toolchain_missing() -> str | None:
    """Why the AVR image or the harness cannot be built here, or None when everything is there."""
    for tool in ("avr-gcc", "avr-size", "avr-objcopy", "pkg-config", "make", "cc"):
        if shutil.which(tool) is None:
            return f"{tool} not found (install gcc-avr avr-libc binutils-avr)"
    if subprocess.run(["pkg-config", "--exists", "simavr"], check=False).returncode != 0:
        return "simavr not found by pkg-config (install libsimavr-dev libelf-dev)"
    return None


def build() -> None:
    """Builds the AVR image, the harness and the fc_t layout file (make is incremental)."""
    subprocess.run(
        ["make", "--no-print-directory", "-s", "-C", str(ROOT), "-f", "firmware/avr.mk",
         "firmware", "sim-hil"],
        check=True,
        stdout=subprocess.PIPE,
    )


def avr_size(elf: Path = ELF) -> dict[str, int]:
    """Section sizes from avr-size -A; flash = .text + .data, sram = .data + .bss + .noinit."""
    out = subprocess.run(["avr-size", "-A", str(elf)], check=True, capture_output=True,
                         text=True).stdout
    sec: dict[str, int] = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sec[parts[0]] = int(parts[1])
    text, data = sec.get(".text", 0), sec.get(".data", 0)
    bss, noinit = sec.get(".bss", 0), sec.get(".noinit", 0)
    return {"text": text, "data": data, "bss": bss, "noinit": noinit,
            "flash": text + data, "sram": data + bss + noinit}


def load_layout(path: Path = LAYOUT) -> dict[str, tuple[int, int]]:
    """fc_t field -> (offset, size), as avr-gcc lays it out."""
    return {name: (off, size) for name, (off, size, _) in load_fields(path).items()}


def load_fields(path: Path = LAYOUT) -> dict[str, tuple[int, int, str]]:
    """fc_t field -> (offset, size, kind): kind "f" float, "i" signed, "u" anything else."""
    lay = {}
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) == 4:
            lay[parts[0]] = (int(parts[1]), int(parts[2]), chr(int(parts[3])))
    return lay


def load_enums(path: Path = LAYOUT) -> dict[str, int]:
    """Enum constants of the firmware (ARM_ARMED, FS_LANDING, ...) with their C values."""
    out = {}
    for line in path.read_text().splitlines():
        if line.startswith("="):
            name, value = line[1:].split()
            out[name] = int(value)
    return out


def field_format(size: int, kind: str) -> str:
    """struct format of one little-endian AVR field."""
    if kind == "f" and size == 4:
        return "f"
    code = {1: "b", 2: "h", 4: "i", 8: "q"}.get(size)
    if code is None:
        return f"{size}s"
    return code if kind == "i" else code.upper()


@dataclass(frozen=True)
class TickReply:
    """What one binary tick returns: ESC widths and periods in us, the loop's last tick in
    cycles, the watched SRAM bytes (in `watch` order) and the firmware's serial output."""

    cycle: int
    state: int
    esc_us: tuple[float, float, float, float]
    period_us: tuple[float, float, float, float]
    tick_cycles: int
    overruns: int
    watched: bytes
    uart: bytes


_TICK_HEAD = struct.Struct("<QB4I4III")


class HilError(RuntimeError):
    pass


def bare_speed(seconds: float = 2.0, elf: Path = BUSY_ELF) -> dict[str, float]:
    """Real-time factors of a plain simavr loop and of the harness's run loop (profiler off and
    on) on the busy-loop image, measured now in one process: the reference for the HIL's speed
    and the cost of the harness's per-instruction bookkeeping."""
    out = subprocess.run([str(HIL_BIN), "--bare", str(elf), str(seconds)], check=True,
                         capture_output=True, text=True).stdout
    return {k: float(v) for k, v in (kv.split("=") for kv in out.split())}


class Hil:
    """One simulated board. Every method is one protocol exchange and waits for its reply."""

    def __init__(self, elf: Path = ELF, twi_fast: bool = False,
                 layout: Path = LAYOUT, flash_image: Path | None = None) -> None:
        # flash_image: run the code a bootloader wrote (megafc_board's flash.bin) instead of the
        # ELF's sections; the ELF still gives the symbols.
        args = ([str(HIL_BIN)] + (["--twi-fast"] if twi_fast else [])
                + (["--flash", str(flash_image)] if flash_image is not None else []) + [str(elf)])
        self.p = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  stderr=subprocess.DEVNULL, bufsize=0, env=dict(os.environ))
        if self.p.stdin is None or self.p.stdout is None:  # both are PIPE: never None
            raise HilError("harness started without its pipes")
        self._in = self.p.stdin
        self._out = self.p.stdout
        ready = self._out.readline().split()
        if not ready or ready[0] != b"ready":
            raise HilError(f"harness did not start: {ready}")
        self._in.write(b"binary\n")
        if self._out.readline().split()[:2] != [b"ok", b"binary"]:
            raise HilError("harness did not switch to binary framing")
        self.fields = load_fields(layout) if layout.exists() else {}
        self.layout = {k: (off, size) for k, (off, size, _) in self.fields.items()}
        self.enums = load_enums(layout) if layout.exists() else {}
        self.fc_addr = self.sym("fc")[0]
        self._watch_fmt = "<"

    # -- protocol -----------------------------------------------------------------------------
    def _read_exact(self, n: int) -> bytes:
        buf = self._out.read(n)
        while buf is not None and len(buf) < n:
            more = self._out.read(n - len(buf))
            if not more:
                break
            buf += more
        if buf is None or len(buf) < n:
            raise HilError("harness closed its output")
        return buf

    def _exchange(self, op: bytes, payload: bytes) -> tuple[bytes, bytes]:
        try:
            self._in.write(op + struct.pack("<I", len(payload)) + payload)
        except (BrokenPipeError, OSError) as e:
            raise HilError(f"harness gone: {e}") from e
        head = self._read_exact(5)
        (n,) = struct.unpack_from("<I", head, 1)
        return head[:1], self._read_exact(n)

    def cmd(self, line: str) -> list[str]:
        op, body = self._exchange(b"C", line.encode())
        reply = body.decode().split()
        if op != b"C" or not reply:
            raise HilError(f"harness failed on {line!r}: {body!r}")
        if reply[0] != "ok":
            raise HilError(" ".join(reply))
        return reply[1:]

    def watch(self, addr: int | str, n: int, fmt: str | None = None) -> None:
        """Adds SRAM bytes to what every tick returns; fmt (struct code) decodes them in
        `watched_values`."""
        self.cmd(f"watch {addr} {n}")
        self._watch_fmt += fmt if fmt else f"{n}s"

    def watch_field(self, field: str) -> None:
        off, size, kind = self.fields[field]
        self.watch(self.fc_addr + off, size, field_format(size, kind))

    def watched_values(self, reply: TickReply) -> tuple[object, ...]:
        return struct.unpack(self._watch_fmt, reply.watched)

    def tick(self, cycles: int, adc_mv: int | None = None, rc: tuple[int, ...] = (),
             writes: tuple[tuple[int, int, bytes], ...] = (), uart: bytes = b"") -> TickReply:
        """One binary exchange: set the inputs, run `cycles`, read the outputs."""
        parts = [struct.pack("<IHB", cycles, 0xFFFF if adc_mv is None else adc_mv, len(rc)),
                 struct.pack(f"<{len(rc)}H", *rc), bytes([len(writes)])]
        for addr, reg, data in writes:
            parts.append(bytes((addr, reg, len(data))) + data)
        parts.append(struct.pack("<H", len(uart)) + uart)
        op, body = self._exchange(b"T", b"".join(parts))
        if op != b"T":
            raise HilError(body.decode(errors="replace"))
        h = _TICK_HEAD.unpack_from(body)
        off = _TICK_HEAD.size
        (nw,) = struct.unpack_from("<H", body, off)
        watched = body[off + 2:off + 2 + nw]
        off += 2 + nw
        (nu,) = struct.unpack_from("<H", body, off)
        uart_out = body[off + 2:off + 2 + nu]
        return TickReply(h[0], h[1], tuple(c / CYCLES_PER_US for c in h[2:6]),
                         tuple(c / CYCLES_PER_US for c in h[6:10]),
                         h[10], h[11], watched, uart_out)

    def profile(self, on: bool) -> None:
        self.cmd("profile on" if on else "profile off")

    def profile_table(self, what: str) -> tuple[dict[str, int], dict[str, list[int]]]:
        """("funcs" or "stages") -> (window figures, name -> [cycles] for a function,
        [cycles, most in one tick, share of the worst tick] for a stage or vector)."""
        head: dict[str, int] = {}
        rows: dict[str, list[int]] = {}
        for kv in self.cmd(f"profile {what}"):
            k, v = kv.rsplit("=", 1)
            if k in ("total", "busy", "in_tick", "tick_sum", "ticks", "worst_tick"):
                head[k] = int(v)
            else:
                rows[k] = [int(x) for x in v.split("/")]
        return head, rows

    def close(self) -> None:
        if self.p.poll() is None:
            try:
                self.cmd("quit")
            except (HilError, BrokenPipeError, OSError):
                pass
            try:
                self.p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()

    def __enter__(self) -> Hil:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def run_us(self, us: int) -> str:
        return self.cmd(f"run_us {int(us)}")[1]

    def run(self, cycles: int) -> str:
        return self.cmd(f"run {int(cycles)}")[1]

    def rc(self, *widths_us: int) -> None:
        self.cmd("rc " + " ".join(str(int(w)) for w in widths_us))

    def adc(self, millivolts: int) -> None:
        self.cmd(f"adc {int(millivolts)}")

    def esc(self) -> tuple[list[float], list[float]]:
        v = [float(x) for x in self.cmd("esc")]
        return v[:4], v[4:]

    def esc_stats(self) -> list[dict[str, float]]:
        """Per motor since the last call: n pulses, width min/max, period min/max (us)."""
        v = self.cmd("esc_stats")
        out = []
        for i in range(4):
            n, wmin, wmax, pmin, pmax = v[5 * i:5 * i + 5]
            out.append({"n": int(n), "wmin": float(wmin), "wmax": float(wmax),
                        "pmin": float(pmin), "pmax": float(pmax)})
        return out

    def uart_rx(self, data: bytes) -> None:
        self.cmd("uart_rx " + (data.hex() or "-"))

    def uart_tx(self) -> bytes:
        h = self.cmd("uart_tx")[0]
        return b"" if h == "-" else bytes.fromhex(h)

    def sym(self, name: str) -> tuple[int, int]:
        a, size, _ = self.cmd(f"sym {name}")
        return int(a), int(size)

    def peek(self, addr: int | str, n: int) -> bytes:
        h = self.cmd(f"peek {addr} {n}")[0]
        return b"" if h == "-" else bytes.fromhex(h)

    def eeprom_get(self, offset: int = 0, length: int = 4096) -> bytes:
        return bytes.fromhex(self.cmd(f"eeprom_get {offset} {length}")[0])

    def eeprom_set(self, data: bytes, offset: int = 0) -> None:
        self.cmd(f"eeprom_set {offset} {data.hex()}")

    def stats(self) -> dict[str, str]:
        return dict(kv.split("=", 1) for kv in self.cmd("stats"))

    def stats_reset(self) -> None:
        self.cmd("stats_reset")

    def i2c_dev(self, addr: int, present: bool = True) -> None:
        self.cmd(f"i2c_dev {addr} {int(present)}")

    def i2c_wire(self, addr: int, gate: tuple[int, int, int] | None,
                 clear: tuple[int, int, int] | None) -> None:
        g = gate or (0, 0, 0)
        c = clear or (0, 0, 0)
        self.cmd(f"i2c_wire {addr} {g[0]} {g[1]} {g[2]} {c[0]} {c[1]} {c[2]}")

    def i2c_get(self, addr: int, reg: int, n: int) -> bytes:
        """What a register file holds (what the firmware wrote)."""
        r = self.cmd(f"i2c_get {addr} {reg} {n}")
        return bytes.fromhex(r[0]) if r else b""

    def i2c_noise(self, addr: int, reg: int) -> None:
        """Bit 0 of `reg` flips after each read (0 = off): a still board's sensor noise, without
        which the firmware calls the data frozen."""
        self.cmd(f"i2c_noise {addr} {reg}")

    def i2c_set(self, addr: int, reg: int, data: bytes) -> None:
        self.cmd(f"i2c_set {addr} {reg} {data.hex()}")

    def still_mpu6050(self, noise: bool = True) -> None:
        """A level, still MPU6050 at 0x68 (accel z = +1 g, no rotation); with `noise`, TEMP_OUT_L's
        lowest bit moves as a real chip's does (without it the firmware calls the data frozen)."""
        self.i2c_dev(0x68)
        self.i2c_set(0x68, 0x75, bytes([0x68]))  # WHO_AM_I
        # ACCEL_XOUT_H..GYRO_ZOUT_L, big-endian: ax ay az temp gx gy gz
        self.i2c_set(0x68, 0x3B, struct.pack(">7h", 0, 0, 4096, 0, 0, 0, 0))
        if noise:
            self.i2c_noise(0x68, 0x42)  # TEMP_OUT_L

    # -- fc_t fields (little-endian AVR layout from fc_layout.txt) ------------------------------
    def fc_bytes(self, field: str) -> bytes:
        off, size = self.layout[field]
        return self.peek(self.fc_addr + off, size)

    def fc_u16s(self, field: str) -> list[int]:
        b = self.fc_bytes(field)
        return list(struct.unpack(f"<{len(b) // 2}H", b))

    def fc_uint(self, field: str) -> int:
        return int.from_bytes(self.fc_bytes(field), "little")

    def fc_float(self, field: str) -> float:
        return struct.unpack("<f", self.fc_bytes(field))[0]
