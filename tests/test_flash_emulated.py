"""The flash path end to end: `make flash` (stock avrdude) programs an emulated Mega 2560 through
its stock stk500v2 bootloader, and the flashed image boots and speaks MAVLink.

Each test owns a board (its flash and EEPROM in a temporary folder). Wall time is real: the board
runs at wall-clock pace because avrdude and the bootloader both keep time.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from pymavlink import mavutil

from megafc.hil import flash, harness

_missing = flash.bootloader_missing()
pytestmark = pytest.mark.skipif(_missing is not None, reason=f"flash path absent: {_missing}")

APP_END = flash.BOOT_SECTION


@pytest.fixture(scope="module", autouse=True)
def _built() -> None:
    harness.build()
    flash.build_board()


def _image_bytes(tmp: Path) -> bytes:
    """The application bytes `make firmware` put into the HEX (.text + .data), from address 0."""
    out = tmp / "image.bin"
    subprocess.run(["avr-objcopy", "-I", "ihex", "-O", "binary",
                    str(harness.BUILD / "avr" / "megafc.hex"), str(out)], check=True)
    return out.read_bytes()


def _set_and_save(port: str, name: str, value: float) -> float:
    """PARAM_SET, then MAV_CMD_PREFLIGHT_STORAGE write, over the board's port; the echoed value."""
    conn = mavutil.mavlink_connection(port, baud=115200, source_system=255, source_component=190)
    try:
        assert conn.wait_heartbeat(timeout=30) is not None, "no HEARTBEAT before the set"
        echoed = None
        for _ in range(10):
            conn.mav.param_set_send(1, 1, name.encode(), value,
                                    mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
            m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
            if m is not None and m.param_id == name:
                echoed = m.param_value
                break
        assert echoed is not None, "no PARAM_VALUE for the set"
        for _ in range(10):
            conn.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_PREFLIGHT_STORAGE, 0,
                                       1, 0, 0, 0, 0, 0, 0)
            ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
            if ack is not None and ack.command == mavutil.mavlink.MAV_CMD_PREFLIGHT_STORAGE:
                assert ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
                return float(echoed)
        raise AssertionError("no COMMAND_ACK for the save")
    finally:
        conn.close()


def _read_param(port: str, name: str) -> float:
    conn = mavutil.mavlink_connection(port, baud=115200, source_system=255, source_component=190)
    try:
        assert conn.wait_heartbeat(timeout=30) is not None, "no HEARTBEAT after the re-flash"
        for _ in range(10):
            conn.mav.param_request_read_send(1, 1, name.encode(), -1)
            m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
            if m is not None and m.param_id == name:
                return float(m.param_value)
        raise AssertionError(f"no PARAM_VALUE for {name}")
    finally:
        conn.close()


def test_blank_board_is_flashed_verified_and_boots(tmp_path: Path) -> None:
    with flash.EmulatedMega(tmp_path) as board:
        res = flash.flash_and_boot(board)
        again, _ = flash.wait_heartbeat(board.port)
    assert res.avrdude_rc == 0, res.avrdude_output
    assert res.avrdude_verified, res.avrdude_output
    # The stock bootloader answered as an ATmega2560 (avrdude checks the signature).
    assert "0x1e9801" in res.avrdude_output
    assert res.heartbeat is not None, "no HEARTBEAT from the flashed application"
    assert res.heartbeat["sysid"] == 1 and res.heartbeat["compid"] == 1
    assert res.heartbeat["type"] == mavutil.mavlink.MAV_TYPE_QUADROTOR
    # Every open of the port reset the board, as the Mega's DTR does: avrdude's, then two
    # ground-station opens, each answered by a booted application.
    assert again is not None
    assert sum("port opened" in e for e in board.events()) == 3, board.events()
    # What the bootloader wrote through SPM is the HEX byte for byte; the rest of the
    # application section is still erased, the boot section still holds the bootloader.
    img = _image_bytes(tmp_path)
    fl = flash.flash_image(tmp_path)
    assert fl[: len(img)] == img
    assert set(fl[len(img) + 256: APP_END]) == {0xFF}
    assert fl[APP_END: APP_END + 2] != b"\xff\xff"


def test_eeprom_survives_a_reflash(tmp_path: Path) -> None:
    with flash.EmulatedMega(tmp_path) as board:
        assert flash.flash_and_boot(board).ok
        saved = _set_and_save(board.port, "RATE_Y_P", 6.5)
        assert saved == pytest.approx(6.5)
    # Power cycle (the board process ends and starts again from its files), then a re-flash.
    with flash.EmulatedMega(tmp_path) as board:
        res = flash.flash_and_boot(board)
        assert res.ok, res.avrdude_output
        assert _read_param(board.port, "RATE_Y_P") == pytest.approx(6.5)


def test_corrupted_hex_is_refused_and_the_old_image_still_boots(tmp_path: Path) -> None:
    with flash.EmulatedMega(tmp_path) as board:
        assert flash.flash_and_boot(board).ok
    before = flash.flash_image(tmp_path)
    lines = (harness.BUILD / "avr" / "megafc.hex").read_text().splitlines()
    mid = len(lines) // 2
    rec = lines[mid]
    # One data digit changed, the checksum left as it was: a damaged record.
    digit = "1" if rec[12] != "1" else "2"
    lines[mid] = rec[:12] + digit + rec[13:]
    bad = tmp_path / "bad.hex"
    bad.write_text("\n".join(lines) + "\n")
    with flash.EmulatedMega(tmp_path) as board:
        rc, out, _ = flash.run_make_flash(board.port, bad)
        assert rc != 0
        assert "checksum" in out.lower(), out
        hb, _ = flash.wait_heartbeat(board.port)
        assert hb is not None, "the old image no longer boots"
    assert flash.flash_image(tmp_path)[:APP_END] == before[:APP_END]


def test_image_reaching_the_boot_section_is_refused_before_avrdude(tmp_path: Path) -> None:
    big = tmp_path / "big.bin"
    big.write_bytes(b"\x00" * (APP_END + 16))
    big_hex = tmp_path / "big.hex"
    subprocess.run(["avr-objcopy", "-I", "binary", "-O", "ihex", str(big), str(big_hex)],
                   check=True)
    with flash.EmulatedMega(tmp_path) as board:
        rc, out, secs = flash.run_make_flash(board.port, big_hex)
        assert rc != 0
        assert "boot section" in out, out
        assert "avrdude:" not in out  # refused before avrdude ran
    assert secs < 30
    board_log = " ".join(board.events())
    assert "port opened" not in board_log  # nobody opened the board's port


def test_make_firmware_refuses_an_image_in_the_boot_section(tmp_path: Path) -> None:
    # The same image against a boot section placed below its end: `make firmware`'s own check.
    r = subprocess.run(["make", "--no-print-directory", "-s", "-C", str(harness.ROOT), "-f",
                        "firmware/avr.mk", "firmware", f"AVR_BUILD={tmp_path}/avr",
                        "AVR_BOOT_START=0x1000"], check=False, capture_output=True, text=True)
    assert r.returncode != 0
    assert "boot section" in r.stderr
    assert not (tmp_path / "avr" / "megafc.hex").exists()


def test_hil_flies_the_programmed_image_as_the_elf(tmp_path: Path) -> None:
    """The HIL hover on the code avrdude wrote through the bootloader gives the report the ELF
    gives: the same bytes run, so the same flight, to the last digit."""
    from megafc.hil.backend import HilBackend
    from megafc.scenario.runner import RunConfig, run

    with flash.EmulatedMega(tmp_path) as board:
        assert flash.flash_and_boot(board).ok
    image = tmp_path / "flash.bin"
    reports = []
    for flash_image in (None, image):
        backend = HilBackend(flash_image=flash_image)
        try:
            reports.append(run(RunConfig(scenario="hover", duration=4.0), backend).report)
        finally:
            backend.close()
    elf, programmed = reports
    for key in ("attitude_rms_deg", "attitude_peak_deg", "estimate_error_rms_deg",
                "altitude_rms_m", "loop_overruns", "max_tilt_deg", "flight_seconds",
                "final_state", "loop_cycles", "stack_free_min_bytes"):
        assert programmed[key] == elf[key], key
    assert programmed["armed"] and not programmed["crashed"]
    # The option is wired through: a file that is no flash image stops the harness at start.
    bad = tmp_path / "short.bin"
    bad.write_bytes(b"\xff" * 100)
    backend = HilBackend(flash_image=bad)
    with pytest.raises(harness.HilError, match="did not start"):
        run(RunConfig(scenario="hover", duration=1.0), backend)
    backend.close()
