"""Magnetometer end to end in SIL: `megafc magcal --apply` calibrates the served vehicle being
turned by hand; the calibration then gives the heading in a hovering yaw turn; the parameters
survive a save and a reboot; SYS_STATUS says when the compass is used."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from mav_harness import Gcs, boot, mav
from sil_server import megafc, sil_server

from megafc.plant.sensors import MagConfig
from megafc.scenario import handheld
from megafc.scenario.runner import RunConfig, run
from megafc.sil.backend import SilBackend

os.environ.setdefault("MAVLINK20", "1")

DISTORTION = {"hard_iron_ut": [-25.0, 18.0, 30.0],
              "soft_iron": [[0.94, 0.05, -0.03], [0.05, 1.07, 0.02], [-0.03, 0.02, 1.01]]}


def _errors(rep: dict, mag: MagConfig) -> tuple[float, float]:
    tc = handheld.true_calibration(mag)
    b, wt = np.array(tc["offset_mG"]), np.array(tc["soft_iron"])
    off = 100 * np.linalg.norm(np.array(rep["offset_mG"]) - b) / tc["field_mG"]
    w = 100 * np.linalg.norm(np.array(rep["soft_iron"]) - wt) / np.linalg.norm(wt)
    return float(off), float(w)


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, MagConfig, Path]:
    """The two commands of the README against a vehicle with a distortion from a file."""
    d = tmp_path_factory.mktemp("magcal")
    (d / "distortion.json").write_text(json.dumps(DISTORTION))
    mag = handheld.distortion(MagConfig(), d / "distortion.json")
    with sil_server(speedup=10.0, extra=("--scenario", "magcal", "--mag-distortion",
                                         str(d / "distortion.json"))) as url:
        r = megafc("magcal", "--connect", url, "--apply", "--report", str(d / "cal.json"),
                   "--plot", str(d / "cal.png"), timeout=240)
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads((d / "cal.json").read_text()), mag, d / "cal.json"


def test_live_calibration_recovers_the_distortion(calibrated):
    rep, mag, path = calibrated
    assert rep["accepted"] and rep["stopped"] == "coverage and count reached"
    off, w = _errors(rep, mag)
    assert off <= 1.0 and w <= 2.0, (off, w)
    noise_mg = mag.noise_ut * 10.0
    # fitness: the injected noise plus the 1 mG rounding of RAW_IMU and the AK8963's 1.5 mG steps
    assert 0.9 * noise_mg <= rep["fitness_mG"] <= 1.25 * noise_mg
    a = rep["apply"]
    assert a["ok"] and a["saved"] and a["check"]["sys_status_mag_used"]
    assert abs(a["check"]["field_ratio"] - 1.0) < 0.02
    assert path.with_suffix(".png").stat().st_size > 10_000


def test_heading_in_a_hovering_yaw_turn(calibrated):
    _rep, mag, path = calibrated
    params = handheld.report_params(path)
    with_cal = run(RunConfig(scenario="heading", params=params, mag=mag), SilBackend()).report
    assert not with_cal["crashed"]
    h = with_cal["heading_error"]
    assert h["turned_deg"] >= 355.0
    assert h["rms_deg"] <= 1.0, h
    gyro_only = run(RunConfig(scenario="heading", mag=mag), SilBackend()).report
    assert gyro_only["heading_error"]["rms_deg"] > 20.0  # starts facing 40 deg, yaw from 0


def test_heading_command_line(calibrated, tmp_path: Path):
    _, _, path = calibrated
    (tmp_path / "d.json").write_text(json.dumps(DISTORTION))
    r = megafc("sil", "--scenario", "heading", "--mag-cal", str(path), "--mag-distortion",
               str(tmp_path / "d.json"), "--json", "--quiet", timeout=240)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["heading_error"]["rms_deg"] <= 1.0
    assert megafc("sil", "--scenario", "magcal").returncode == 2  # only served


def test_parameters_survive_save_and_reboot(calibrated):
    _rep, _, path = calibrated
    params = handheld.report_params(path)
    g = Gcs(boot(erase=True))
    g.run(2.5)
    for name, value in params.items():
        g.param_set(name, value)
    g.run(0.5)
    ack = g.command(mav.MAV_CMD_PREFLIGHT_STORAGE, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    g2 = Gcs(boot(erase=False))  # power cycle: the EEPROM keeps its content
    g2.run(2.5)
    for name, value in params.items():
        assert g2.fw.param(name) == pytest.approx(value, rel=1e-6), name
    st = g2.wait_type("SYS_STATUS")
    assert st.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_SENSOR_3D_MAG


def test_uncalibrated_compass_is_present_but_not_enabled():
    g = Gcs(boot(erase=True))
    g.run(2.5)
    st = g.wait_type("SYS_STATUS")
    assert st.onboard_control_sensors_present & mav.MAV_SYS_STATUS_SENSOR_3D_MAG
    assert not st.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_SENSOR_3D_MAG
    g6050 = Gcs(boot(erase=True, imu="mpu6050"))  # no magnetometer at all
    g6050.run(2.5)
    st = g6050.wait_type("SYS_STATUS")
    assert not st.onboard_control_sensors_present & mav.MAV_SYS_STATUS_SENSOR_3D_MAG


@pytest.mark.parametrize("seed", [3, 8])
def test_heading_with_random_distortions(seed: int):
    mag = handheld.distortion(MagConfig(), seed=seed)
    params = handheld.calibration_params(handheld.true_calibration(mag))
    rep = run(RunConfig(scenario="heading", params=params, mag=mag, seed=seed),
              SilBackend()).report
    assert rep["heading_error"]["rms_deg"] <= 1.0
