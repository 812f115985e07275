"""Client of build/sim_hil/megafc_hil, the simavr harness (line protocol: sim_hil/README.md).

Used by tests/test_avr_*.py and megafc.hil.bench; the HIL backend of the scenario runner will
drive the image through it too.
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]  # host/megafc/hil/harness.py -> repo
BUILD = ROOT / "build"
ELF = BUILD / "avr" / "megafc.elf"
HIL_BIN = BUILD / "sim_hil" / "megafc_hil"
LAYOUT = BUILD / "sim_hil" / "fc_layout.txt"
CYCLES_PER_US = 16
FRAME_CYCLES = 64000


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
    lay = {}
    for line in path.read_text().splitlines():
        name, off, size = line.split()
        lay[name] = (int(off), int(size))
    return lay


class HilError(RuntimeError):
    pass


class Hil:
    """One simulated board. Every method is one protocol command and waits for its reply."""

    def __init__(self, elf: Path = ELF, twi_fast: bool = False,
                 layout: Path = LAYOUT) -> None:
        args = [str(HIL_BIN)] + (["--twi-fast"] if twi_fast else []) + [str(elf)]
        self.p = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  stderr=subprocess.DEVNULL, text=True, bufsize=1,
                                  env=dict(os.environ))
        ready = self.p.stdout.readline().split()
        if not ready or ready[0] != "ready":
            raise HilError(f"harness did not start: {ready}")
        self.layout = load_layout(layout) if layout.exists() else {}
        self.fc_addr = self.sym("fc")[0]

    # -- protocol -----------------------------------------------------------------------------
    def cmd(self, line: str) -> list[str]:
        self.p.stdin.write(line + "\n")
        self.p.stdin.flush()
        reply = self.p.stdout.readline().split()
        if not reply:
            raise HilError(f"harness died on {line!r}")
        if reply[0] != "ok":
            raise HilError(" ".join(reply))
        return reply[1:]

    def close(self) -> None:
        if self.p.poll() is None:
            try:
                self.cmd("quit")
            except (HilError, BrokenPipeError, OSError):
                pass
            self.p.wait(timeout=10)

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
