"""Parameter protocol through the native firmware: download, read, set, refusals, EEPROM."""

from __future__ import annotations

import math

import pytest
from mav_harness import Gcs, boot, mav, stats

from megafc._fc import lib


@pytest.fixture()
def gcs() -> Gcs:
    g = Gcs(boot())
    g.run(0.1)
    return g


def download(g: Gcs, timeout: float = 3.0) -> dict[int, object]:
    g.msgs.clear()
    t0 = g.t
    g.send(g.link.param_request_list_encode(1, 1))
    got: dict[int, object] = {}
    end = g.t + timeout
    while len(got) < lib.PARAM_COUNT and g.t < end:
        g.tick()
        for m in g.of_type("PARAM_VALUE"):
            got[m.param_index] = m
    g.download_s = g.t - t0  # type: ignore[attr-defined]
    return got


def test_full_download_exact_count_and_names(gcs: Gcs):
    got = download(gcs)
    assert sorted(got) == list(range(lib.PARAM_COUNT))
    names = gcs.fw.param_names()
    for i, m in got.items():
        assert m.param_count == lib.PARAM_COUNT
        assert m.param_id == names[i]
        assert m.param_value == pytest.approx(gcs.fw.param(names[i]))
        is_int = lib.param_type(i) == lib.PARAM_T_INT
        assert m.param_type == (mav.MAV_PARAM_TYPE_INT32 if is_int else mav.MAV_PARAM_TYPE_REAL32)


def test_download_within_two_seconds_at_115200_with_streams_on(gcs: Gcs):
    got = download(gcs)
    assert len(got) == lib.PARAM_COUNT
    assert gcs.download_s <= 2.0, gcs.download_s
    # the streams kept flowing meanwhile
    assert len(gcs.of_type("ATTITUDE")) > 0


def test_each_index_once_per_request(gcs: Gcs):
    download(gcs)
    idx = [m.param_index for m in gcs.of_type("PARAM_VALUE")]
    assert len(idx) == len(set(idx)) == lib.PARAM_COUNT


def test_read_by_name_and_by_index(gcs: Gcs):
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"ANGLE_MAX", -1))
    m = gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX")
    assert m.param_value == pytest.approx(33.0)
    i = lib.param_find(b"ESC_IDLE")
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"", i))
    m = gcs.wait_type("PARAM_VALUE", param_index=i)
    assert m.param_id == "ESC_IDLE"


def test_read_unknown_says_why(gcs: Gcs):
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"NO_SUCH", -1))
    t = gcs.wait_type("STATUSTEXT")
    assert "NO_SUCH" in t.text and "no such parameter" in t.text
    gcs.send(gcs.link.param_request_read_encode(1, 1, b"", 999))
    t = gcs.wait_type("STATUSTEXT")
    assert "999" in t.text


def test_set_answers_with_new_value(gcs: Gcs):
    gcs.param_set("ANGLE_MAX", 25.5)
    m = gcs.wait_type("PARAM_VALUE", param_id="ANGLE_MAX")
    assert m.param_value == pytest.approx(25.5)
    assert gcs.fw.param("ANGLE_MAX") == pytest.approx(25.5)


def test_set_16_char_name(gcs: Gcs):
    # names of exactly 16 characters travel without a terminating NUL
    name = "ANGLE_RATE_MAX"
    gcs.param_set(name, 300.0)
    assert gcs.wait_type("PARAM_VALUE", param_id=name).param_value == pytest.approx(300.0)


@pytest.mark.parametrize(
    ("name", "value", "reason"),
    [
        ("ANGLE_MAX", math.nan, "not a finite number"),
        ("ANGLE_MAX", math.inf, "not a finite number"),
        ("ANGLE_MAX", 99.0, "out of range 5..60"),
        ("RATE_RP_D", -1.0, "out of range 0..2"),
        ("ESC_IDLE", 1100.5, "not an integer"),
    ],
)
def test_refused_set_changes_nothing_and_says_why(gcs: Gcs, name, value, reason):
    before = gcs.fw.param(name)
    gcs.param_set(name, value)
    m = gcs.wait_type("PARAM_VALUE", param_id=name)
    assert m.param_value == pytest.approx(before)  # PARAM_VALUE even when refused
    assert gcs.fw.param(name) == pytest.approx(before)
    t = gcs.wait_type("STATUSTEXT")
    assert t.text.startswith(name) and reason in t.text, t.text
    assert t.severity == mav.MAV_SEVERITY_WARNING


def test_refused_unknown_name(gcs: Gcs):
    gcs.param_set("NOT_A_PARAM", 1.0)
    t = gcs.wait_type("STATUSTEXT")
    assert t.text == "NOT_A_PARAM: no such parameter"


def test_armed_lock_refuses_esc_range(gcs: Gcs):
    gcs.run(2.5)  # start-up gyro calibration
    ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    gcs.param_set("ESC_MAX", 1700)
    m = gcs.wait_type("PARAM_VALUE", param_id="ESC_MAX")
    assert m.param_value == 1800
    assert "only while disarmed" in gcs.wait_type("STATUSTEXT", timeout=1).text
    gcs.param_set("ANGLE_P", 6.0)  # not flagged: fine while armed
    assert gcs.wait_type("PARAM_VALUE", param_id="ANGLE_P").param_value == pytest.approx(6.0)


def test_other_targets_ignored(gcs: Gcs):
    gcs.send(gcs.link.param_set_encode(7, 1, b"ANGLE_MAX", 20.0, 9))
    gcs.run(0.2)
    assert gcs.fw.param("ANGLE_MAX") == pytest.approx(33.0)
    assert not [m for m in gcs.of_type("PARAM_VALUE") if m.param_id == "ANGLE_MAX"]


def storage(g: Gcs, action: int):
    return g.command(mav.MAV_CMD_PREFLIGHT_STORAGE, action)


def test_eeprom_round_trip_through_reboot(gcs: Gcs):
    gcs.param_set("ANGLE_MAX", 21.0)
    gcs.param_set("ESC_IDLE", 1120)
    gcs.run(0.2)
    ack = storage(gcs, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert any(t.startswith("Params saved") for t in gcs.texts()) or gcs.wait_type("STATUSTEXT")
    # reboot, EEPROM kept
    g2 = Gcs(boot(erase=False))
    g2.run(0.3)
    assert g2.fw.param("ANGLE_MAX") == pytest.approx(21.0)
    assert g2.fw.param("ESC_IDLE") == 1120
    assert not any("defaults" in t for t in g2.texts())


def test_storage_load_and_defaults(gcs: Gcs):
    gcs.param_set("ANGLE_MAX", 21.0)
    gcs.run(0.1)
    assert storage(gcs, 1).result == mav.MAV_RESULT_ACCEPTED
    gcs.param_set("ANGLE_MAX", 40.0)
    gcs.run(0.1)
    assert storage(gcs, 0).result == mav.MAV_RESULT_ACCEPTED
    assert gcs.fw.param("ANGLE_MAX") == pytest.approx(21.0)
    assert storage(gcs, 2).result == mav.MAV_RESULT_ACCEPTED
    assert gcs.fw.param("ANGLE_MAX") == pytest.approx(33.0)
    assert storage(gcs, 7).result == mav.MAV_RESULT_UNSUPPORTED


def test_load_from_blank_eeprom_fails_and_keeps_values(gcs: Gcs):
    gcs.param_set("ANGLE_MAX", 22.0)
    gcs.run(0.1)
    ack = storage(gcs, 0)
    assert ack.result == mav.MAV_RESULT_FAILED
    assert gcs.fw.param("ANGLE_MAX") == pytest.approx(22.0)
    texts = [*gcs.texts(), gcs.wait_type("STATUSTEXT").text]
    assert any("load failed" in t and "blank" in t for t in texts)


def saved_image() -> bytes:
    g = Gcs(boot())
    g.param_set("ANGLE_MAX", 21.0)
    g.run(0.1)
    assert storage(g, 1).result == mav.MAV_RESULT_ACCEPTED
    return bytes(g.fw.eeprom[: lib.param_image_size()])


@pytest.mark.parametrize(
    ("offset", "reason"),
    [(0, "blank"), (2, "CRC bad"), (4, "CRC bad"), (12, "CRC bad"), (-1, "CRC bad")],
)
def test_corrupt_image_falls_back_to_defaults_with_text(offset, reason):
    img = bytearray(saved_image())
    pos = offset if offset >= 0 else len(img) + offset
    img[pos] ^= 0x5A
    f = boot(erase=False)
    f.eeprom[: len(img)] = bytes(img)
    f = boot(erase=False)
    g = Gcs(f)
    g.run(0.3)
    assert f.param("ANGLE_MAX") == pytest.approx(33.0)
    texts = [t for t in g.texts() if "defaults" in t]
    assert texts and reason in texts[0], g.texts()
    assert g.of_type("STATUSTEXT")[0].severity <= mav.MAV_SEVERITY_WARNING


def test_old_layout_image_says_so():
    f = boot()
    f.eeprom[0:2] = (0x4D46).to_bytes(2, "little")  # the index-based image of firmware <= 0.1
    f = boot(erase=False)
    g = Gcs(f)
    g.run(0.3)
    assert any("of another layout" in t for t in g.texts()), g.texts()


def test_identical_save_not_rewritten_and_rate_limited(gcs: Gcs):
    assert storage(gcs, 1).result == mav.MAV_RESULT_ACCEPTED
    writes = gcs.fw.hal.eeprom_writes
    assert storage(gcs, 1).result == mav.MAV_RESULT_ACCEPTED
    assert gcs.fw.hal.eeprom_writes == writes
    assert "Params unchanged: EEPROM not rewritten" in [*gcs.texts(),
                                                        gcs.wait_type("STATUSTEXT").text]
    gcs.param_set("ANGLE_MAX", 23.0)
    gcs.run(0.1)
    assert storage(gcs, 1).result == mav.MAV_RESULT_TEMPORARILY_REJECTED  # < 2 s after a write
    gcs.run(2.0)
    assert storage(gcs, 1).result == mav.MAV_RESULT_ACCEPTED


def test_no_frames_lost_or_bad(gcs: Gcs):
    download(gcs)
    s = stats()
    assert s.rx_crc_errors == 0 and s.rx_errors == 0 and s.rx_lost == 0
