"""Parameters survive a firmware update that changes the table: image A sets and saves a value in
every row, image B (rows reordered, one removed pair, two added, a range cut, a type changed)
boots on the same EEPROM and must read back every surviving value, 100 %; the others default and
the boot text says how many. Native build (two cffi modules) and AVR images in simavr."""

from __future__ import annotations

import pytest
from param_variants import NARROWED, avr_elf, native, survivors, value_for, variant_rows

from megafc.hil import harness

EXPECTED_DEFAULTED = 4  # two new rows, the narrowed row's 50 (out of 5..40), the retyped row


def names(mod) -> list[str]:
    out = []
    for i in range(mod.lib.PARAM_COUNT):
        buf = mod.ffi.new("char[17]")
        mod.lib.param_name(i, buf)
        out.append(mod.ffi.string(buf).decode())
    return out


def set_all_and_save(mod) -> dict[str, float]:
    lib = mod.lib
    lib.fc_sim_reset()
    lib.fc_sim_eeprom_erase()
    lib.fc_init(0)
    want = {}
    rows = {r[0]: r for r in variant_rows("pa")}
    for i, n in enumerate(names(mod)):
        v = 50.0 if n == NARROWED else value_for(rows[n])
        assert lib.param_set(i, v) == lib.PARAM_OK, (n, v)
        want[n] = v
    assert lib.param_save(0) == lib.PARAM_SAVE_OK
    return want


def test_native_update_keeps_every_surviving_value():
    a, b = native("pa"), native("pb")
    want = set_all_and_save(a)
    image = bytes(a.ffi.buffer(a.lib.fc_sim_eeprom(), a.lib.HAL_EEPROM_SIZE))
    b.lib.fc_sim_reset()
    b.ffi.memmove(b.lib.fc_sim_eeprom(), image, len(image))
    b.lib.fc_init(0)
    assert b.lib.fc_state().param_load == b.lib.PARAM_LOAD_PARTIAL
    assert b.lib.param_load_defaulted() == EXPECTED_DEFAULTED
    got = {n: float(b.lib.param_values[i]) for i, n in enumerate(names(b))}
    keep = survivors()
    assert len(keep) == len(want) - 4  # all but the two gone rows, the narrowed and the retyped
    kept = [n for n in keep if got[n] == pytest.approx(want[n])]
    assert kept == keep  # 100 % of the surviving values
    for i, n in enumerate(names(b)):
        if n not in keep:
            assert got[n] == pytest.approx(b.lib.param_default(i)), n
    ev = b.ffi.new("fc_event_t *")
    events = []
    while b.lib.fc_event_pop(ev):
        events.append((ev.code, ev.arg))
    assert (b.lib.FC_EVT_PARAM_PARTIAL, EXPECTED_DEFAULTED) in events
    # ... and back: B saves, A boots on it; the rows both know keep B's values
    assert b.lib.param_save(0) == b.lib.PARAM_SAVE_OK
    image = bytes(b.ffi.buffer(b.lib.fc_sim_eeprom(), b.lib.HAL_EEPROM_SIZE))
    a.lib.fc_sim_reset()
    a.ffi.memmove(a.lib.fc_sim_eeprom(), image, len(image))
    a.lib.fc_init(0)
    back = {n: float(a.lib.param_values[i]) for i, n in enumerate(names(a))}
    assert all(back[n] == pytest.approx(want[n]) for n in keep)


_missing = harness.toolchain_missing()


@pytest.mark.skipif(_missing is not None, reason=f"AVR toolchain absent: {_missing}")
def test_avr_update_keeps_every_surviving_value():
    """The same through the real images in simavr: A sets every row over MAVLink and saves
    (MAV_CMD_PREFLIGHT_STORAGE), B boots on A's EEPROM and is read back over MAVLink."""
    import os

    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink.dialects.v20 import common as mavlink2

    harness.build()
    elf_a, elf_b = avr_elf("pa"), avr_elf("pb")
    rows = {r[0]: r for r in variant_rows("pa")}
    link = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    link.robust_parsing = True

    def run(h, seconds: float, msgs: list) -> None:
        for _ in range(round(seconds / 0.05)):
            h.run_us(50_000)
            msgs.extend(link.parse_buffer(h.uart_tx()) or [])

    def board(elf, eeprom: bytes | None):
        h = harness.Hil(elf)
        if eeprom is not None:
            h.eeprom_set(eeprom[:2048])
            h.eeprom_set(eeprom[2048:], 2048)
            assert h.eeprom_get(0, 2048) + h.eeprom_get(2048, 2048) == eeprom
        h.still_mpu6050()
        h.rc(1500, 1500, 1000, 1500)
        return h

    want: dict[str, float] = {}
    msgs: list = []
    with board(elf_a, None) as h:
        run(h, 2.5, msgs)
        for n, r in rows.items():
            # the ids stay: the rest of the exchange is system 255 talking to system 1
            keep_ids = {"MAV_SYSID": 1.0, "MAV_GCS_SYSID": 255.0}
            v = 50.0 if n == NARROWED else keep_ids.get(n, value_for(r))
            want[n] = v
            t = mavlink2.MAV_PARAM_TYPE_INT32 if r[1] == "PARAM_T_INT" else \
                mavlink2.MAV_PARAM_TYPE_REAL32
            h.uart_rx(link.param_set_encode(1, 1, n.encode(), v, t).pack(link))
            run(h, 0.05, msgs)
        run(h, 0.5, msgs)
        h.uart_rx(link.command_long_encode(1, 1, mavlink2.MAV_CMD_PREFLIGHT_STORAGE, 0,
                                           1, 0, 0, 0, 0, 0, 0).pack(link))
        run(h, 3.0, msgs)  # ~400 changed bytes at 3.4 ms each: the save blocks ~1.4 s
        acks = [m for m in msgs if m.get_type() == "COMMAND_ACK"]
        texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
        assert acks and acks[-1].result == mavlink2.MAV_RESULT_ACCEPTED, texts
        image = h.eeprom_get(0, 2048) + h.eeprom_get(2048, 2048)
    msgs = []
    link = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)  # no half frame of A's
    link.robust_parsing = True
    with board(elf_b, image) as h:
        run(h, 2.5, msgs)
        texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
        assert f"Params loaded, at default: {EXPECTED_DEFAULTED}" in texts, texts
        h.uart_rx(link.param_request_list_encode(1, 1).pack(link))
        run(h, 1.5, msgs)
    got = {m.param_id: m.param_value for m in msgs if m.get_type() == "PARAM_VALUE"}
    keep = survivors()
    assert set(keep) <= set(got)
    assert [n for n in keep if got[n] == pytest.approx(want[n])] == keep  # 100 %
