"""STATUSTEXT wording: every flight-core event and telemetry note, through the firmware's own
composer (telemetry/mav_text.c, table-driven recipes), word for word as a human reads it."""

from __future__ import annotations

import pytest

from megafc._fc import ffi, lib


def _text(t: object) -> str:
    return bytes(ffi.buffer(t.s, t.n)).decode()  # type: ignore[attr-defined]


def event(code: int, arg: int = 0) -> tuple[str, int]:
    e = ffi.new("fc_event_t *", {"code": code, "arg": arg})
    t = ffi.new("mav_text_t *")
    sev = lib.mav_event_text(e, t)
    return _text(t), sev


def note(kind: int, code: int = 0, ident: int = 0, value: float = 0.0,
         unknown: bytes = b"") -> tuple[str, int]:
    n = ffi.new("mav_note_t *", {"kind": kind, "code": code, "id": ident, "value": value})
    t = ffi.new("mav_text_t *")
    sev = lib.mav_note_text(n, ffi.new("char[17]", unknown), t)
    return _text(t), sev


WARN, CRIT, INFO, NOTICE = (lib.MAV_TEXT_SEV_WARNING, lib.MAV_TEXT_SEV_CRITICAL,
                            lib.MAV_TEXT_SEV_INFO, lib.MAV_TEXT_SEV_NOTICE)


def fs(phase: int, cause: int = 0) -> int:
    return phase | (cause << 4)


EVENTS = [
    (lib.FC_EVT_BOOT, 0, "megafc booted", INFO),
    (lib.FC_EVT_ARMED, 0, "Armed", INFO),
    (lib.FC_EVT_ARM_REFUSED, lib.ARM_REFUSED_CALIBRATING, "Arm refused: gyro calibrating", WARN),
    (lib.FC_EVT_ARM_REFUSED, lib.ARM_REFUSED_RC, "Arm refused: no RC signal", WARN),
    (lib.FC_EVT_ARM_REFUSED, lib.ARM_REFUSED_BATTERY, "Arm refused: battery low", WARN),
    (lib.FC_EVT_ARM_REFUSED, lib.ARM_REFUSED_FLYING,
     "Arm refused: Disarm refused: not landed", WARN),
    (lib.FC_EVT_FAILSAFE, fs(lib.FS_IDLE), "Failsafe: cleared", NOTICE),
    (lib.FC_EVT_FAILSAFE, fs(lib.FS_GUARD, lib.FS_CAUSE_RX), "Failsafe: RC lost, levelling", CRIT),
    (lib.FC_EVT_FAILSAFE, fs(lib.FS_LANDING, lib.FS_CAUSE_RX), "Failsafe: landing (RC lost)",
     CRIT),
    (lib.FC_EVT_FAILSAFE, fs(lib.FS_LANDING, lib.FS_CAUSE_BATTERY),
     "Failsafe: landing (battery critical)", CRIT),
    (lib.FC_EVT_FAILSAFE, fs(lib.FS_LANDED), "Failsafe: landed, motors off", CRIT),
    (lib.FC_EVT_CRASH, lib.CRASH_INVERTED, "Crash: motors off, disarmed: inverted",
     lib.MAV_TEXT_SEV_EMERGENCY),
    (lib.FC_EVT_CRASH, lib.CRASH_ATTITUDE, "Crash: motors off, disarmed: attitude error",
     lib.MAV_TEXT_SEV_EMERGENCY),
    (lib.FC_EVT_DISARM_REFUSED, 0, "Disarm refused: not landed", WARN),
    (lib.FC_EVT_DISARM_REFUSED, 1, "Disarm refused: not landed (force: param2 21196)", WARN),
    (lib.FC_EVT_IMU_FAULT, lib.MPU_ERR_ABSENT, "IMU fault: no MPU at 0x68", lib.MAV_TEXT_SEV_ERROR),
    (lib.FC_EVT_IMU_FAULT, lib.MPU_ERR_MAG, "IMU fault: AK8963 magnetometer missing", WARN),
    (lib.FC_EVT_IMU_FAULT, lib.MPU_ERR_BUS, "IMU fault: I2C bus error", lib.MAV_TEXT_SEV_ERROR),
    (lib.FC_EVT_PARAM_DEFAULTS, lib.PARAM_LOAD_BAD_CRC, "Params at defaults: EEPROM CRC bad", WARN),
    (lib.FC_EVT_PARAM_PARTIAL, 3, "Params loaded, at default: 3", NOTICE),
    (lib.FC_EVT_OFFBOARD_LOST, lib.OFFB_EXIT_TIMEOUT, "Offboard lost: setpoint timeout", WARN),
    (lib.FC_EVT_OFFBOARD_LOST, lib.OFFB_EXIT_AUX, "Offboard ended: pilot aux switch", WARN),
    (lib.FC_EVT_OFFBOARD_LOST, lib.OFFB_EXIT_GCS_LOST, "Offboard ended: GCS heartbeat lost", WARN),
    (lib.FC_EVT_IMU_HEALTH, (lib.FC_IMU_REPORTED_DEGRADED << 4) | lib.IMUH_CAUSE_BUS,
     "IMU degraded: reads fail", WARN),
    (lib.FC_EVT_IMU_HEALTH, (lib.FC_IMU_REPORTED_CUT << 4) | lib.IMUH_CAUSE_FROZEN,
     "IMU motors stopped: data frozen", CRIT),
    (lib.FC_EVT_IMU_RECOVERED, 0, "IMU recovered after re-init", NOTICE),
    (lib.FC_EVT_BATTERY_BAD, 0, "Battery implausible: compensation fading out", WARN),
    (lib.FC_EVT_LEVEL_CAL_FAILED, 0, "Level calibration failed: board not level", WARN),
    (99, 0, "Event 99", INFO),
]


@pytest.mark.parametrize("code,arg,text,sev", EVENTS)
def test_event_texts(code: int, arg: int, text: str, sev: int) -> None:
    assert event(code, arg) == (text, sev)


def test_battery_texts_carry_the_volts() -> None:
    got, sev = event(lib.FC_EVT_LOW_BATTERY)
    assert got.startswith("Battery low: ") and got.endswith(" V") and sev == WARN
    assert event(lib.FC_EVT_BATTERY_CRIT)[0].startswith("Battery critical: landing at ")


NOTES = [
    (dict(kind=lib.MAV_NOTE_TEXT, code=lib.MAV_T_STORAGE_ARMED), "Storage refused: armed", WARN),
    (dict(kind=lib.MAV_NOTE_TEXT, code=lib.MAV_T_MODE_STAB), "Mode: stabilize", INFO),
    (dict(kind=lib.MAV_NOTE_TEXT, code=lib.MAV_T_MODE_FAILSAFE),
     "Offboard mode refused: RC failsafe", WARN),
    (dict(kind=lib.MAV_NOTE_PARAM_UNKNOWN, unknown=b"NOPE\x1b"), "NOPE?: no such parameter", WARN),
    (dict(kind=lib.MAV_NOTE_PARAM_INDEX, value=300.0), "Param #300: no such parameter", WARN),
    (dict(kind=lib.MAV_NOTE_OFFBOARD, code=lib.OFFB_ERR_QUATERNION),
     "Offboard setpoint refused: quaternion not unit", WARN),
    (dict(kind=lib.MAV_NOTE_LOAD_FAILED, code=lib.PARAM_LOAD_BAD_MAGIC),
     "EEPROM load failed, values kept: blank", WARN),
    (dict(kind=lib.MAV_NOTE_SAVED, value=106.0), "Params saved to EEPROM: 106", INFO),
    (dict(kind=lib.MAV_NOTE_AUTH, ident=7, value=255.0),
     "Refused sysid 7: only MAV_GCS_SYSID 255 commands", WARN),
    (dict(kind=lib.MAV_NOTE_SIGN_REFUSED, code=3, ident=2, value=76.0),
     "Signing: msg 76 refused: bad signature (+2 more re", WARN),
    (dict(kind=lib.MAV_NOTE_SIGN_REFUSED, code=2, value=0.0), "Signing: msg 0 refused: unsigned",
     WARN),
    (dict(kind=lib.MAV_NOTE_MORE_REFUSED, value=5.0), "5 more refused", WARN),
    (dict(kind=lib.MAV_NOTE_SIGNING, code=lib.MAV_SIGN_SET), "Signing key set", NOTICE),
    (dict(kind=lib.MAV_NOTE_SIGNING, code=lib.MAV_SIGN_CLEARED_STICKS),
     "Signing key cleared (sticks)", WARN),
]


@pytest.mark.parametrize("args,text,sev", NOTES)
def test_note_texts(args: dict[str, object], text: str, sev: int) -> None:
    assert note(**args) == (text, sev)  # type: ignore[arg-type]


def test_param_refusal_texts_name_the_bounds() -> None:
    pid = lib.P_RATE_RP_P
    assert note(lib.MAV_NOTE_PARAM_REFUSED, lib.PARAM_ERR_RANGE, pid, 99.0) == (
        "RATE_RP_P=99 refused: out of range 0..20", WARN)
    assert note(lib.MAV_NOTE_PARAM_REFUSED, lib.PARAM_ERR_FLIGHT_RANGE, pid, 9.0) == (
        "RATE_RP_P=9 refused: in flight only 0.5..5", WARN)
    assert note(lib.MAV_NOTE_PARAM_REFUSED, lib.PARAM_ERR_NOT_INT, lib.P_ESC_IDLE, 1.5) == (
        "ESC_IDLE=1.5 refused: not an integer", WARN)
    assert note(lib.MAV_NOTE_PARAM_REFUSED, lib.PARAM_ERR_ARMED, lib.P_ESC_IDLE, 1200.0) == (
        "ESC_IDLE=1200 refused: only while disarmed", WARN)
