#!/usr/bin/env python3
"""Refuses an Intel HEX whose data reaches into the ATmega2560's 8 KB boot section.

The Mega's stk500v2 bootloader lives at 0x3E000-0x3FFFF; an image that overlaps it would either
be refused half-way by the bootloader (lock bits) or, on a board without them, overwrite it and
leave a board that can only be recovered with an ISP programmer. Checked by `make firmware` on
the image it writes and by `make flash` on whatever HEX it is given, before avrdude runs.
Record checksums are avrdude's to check; this only reads addresses.

    hex_check.py FILE.hex [BOOT_START]
"""

from __future__ import annotations

import sys

BOOT_START = 0x3E000


def data_ranges(text: str) -> list[tuple[int, int]]:
    """(start, end) of every data record, extended segment/linear addresses applied."""
    base = 0
    out = []
    for line in text.splitlines():
        line = line.strip()
        if not line.startswith(":") or len(line) < 11:
            continue
        try:
            count = int(line[1:3], 16)
            addr = int(line[3:7], 16)
            rtype = int(line[7:9], 16)
            field = line[9:13]
        except ValueError:
            continue
        if rtype == 0x00:
            out.append((base + addr, base + addr + count))
        elif rtype == 0x02:
            base = int(field, 16) << 4
        elif rtype == 0x04:
            base = int(field, 16) << 16
    return out


def main(argv: list[str]) -> int:
    if len(argv) not in (2, 3):
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    boot = int(argv[2], 0) if len(argv) == 3 else BOOT_START
    try:
        with open(argv[1], encoding="ascii", errors="replace") as f:
            ranges = data_ranges(f.read())
    except OSError as e:
        print(f"error: {argv[1]}: {e.strerror}", file=sys.stderr)
        return 1
    if not ranges:
        print(f"error: {argv[1]}: no data records", file=sys.stderr)
        return 1
    end = max(e for _, e in ranges)
    if end > boot:
        print(f"error: {argv[1]} reaches 0x{end:05X}, into the boot section at 0x{boot:05X} "
              f"(the bootloader); the application must end below it", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
