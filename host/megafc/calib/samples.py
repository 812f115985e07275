"""Magnetometer samples from files: a CSV with a header line naming mx,my,mz (mG, sensor =
body axes as RAW_IMU reports them) or a MAVLink .tlog (RAW_IMU's xmag, ymag, zmag)."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

os.environ.setdefault("MAVLINK20", "1")


class SampleError(ValueError):
    """The file cannot be read as magnetometer samples (the message says why)."""


def load(path: Path) -> np.ndarray:
    if path.suffix.lower() in (".tlog", ".bin", ".log") or _looks_binary(path):
        return load_tlog(path)
    return load_csv(path)


def _looks_binary(path: Path) -> bool:
    head = path.read_bytes()[:512]
    return b"\0" in head


def load_csv(path: Path) -> np.ndarray:
    try:
        text = path.read_text()
    except UnicodeDecodeError as e:
        raise SampleError(f"{path}: not a text file ({e})") from e
    rows = list(csv.reader(line for line in text.splitlines() if line.strip()))
    if not rows:
        raise SampleError(f"{path}: empty file")
    header = [h.strip().lower() for h in rows[0]]
    try:
        cols = [header.index(n) for n in ("mx", "my", "mz")]
    except ValueError as e:
        raise SampleError(f"{path}: the first line must name the columns mx,my,mz "
                          f"(found {','.join(header)})") from e
    out = []
    for lineno, row in enumerate(rows[1:], start=2):
        try:
            out.append([float(row[c]) for c in cols])
        except (ValueError, IndexError) as e:
            raise SampleError(f"{path}:{lineno}: not three numbers mx,my,mz: "
                              f"{','.join(row)!r}") from e
    return np.asarray(out, dtype=float).reshape(-1, 3)


def load_tlog(path: Path) -> np.ndarray:
    from pymavlink import mavutil

    try:
        log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    except Exception as e:  # pymavlink raises plain exceptions on unreadable files
        raise SampleError(f"{path}: cannot open as a MAVLink log: {e}") from e
    out = []
    try:
        while True:
            m = log.recv_match(type="RAW_IMU")
            if m is None:
                break
            out.append((m.xmag, m.ymag, m.zmag))
    except Exception as e:
        raise SampleError(f"{path}: damaged MAVLink log: {e}") from e
    finally:
        log.close()
    if not out:
        raise SampleError(f"{path}: no RAW_IMU messages (not a tlog of a megafc vehicle?)")
    return np.asarray(out, dtype=float)


def save_csv(path: Path, m: np.ndarray) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["mx", "my", "mz"])
        for row in np.asarray(m):
            w.writerow([f"{v:g}" for v in row])
