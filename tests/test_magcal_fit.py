"""Host magnetometer fit: known distortions recovered within the goals, refusals, file input,
the command's report and exit status."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from magcal_data import FIELD, NOISE, distortion, errors, level_only, samples

from megafc.calib import fit as calfit
from megafc.calib.samples import SampleError, load, save_csv

os.environ.setdefault("MAVLINK20", "1")


@pytest.mark.parametrize("seed", range(6))
def test_full_coverage_recovers_distortion(seed: int):
    m, b, wt = samples(seed)
    res = calfit.fit(m)
    assert res.accepted, res.reason
    off_pct, w_pct = errors(res.offset_mG, np.array(res.soft_iron), b, wt)
    assert off_pct <= 1.0
    assert w_pct <= 2.0
    assert abs(res.fitness_mG - NOISE) <= 0.1 * NOISE
    assert res.coverage_pct >= 95.0
    w = np.array(res.soft_iron)
    assert np.allclose(w, w.T) and abs(np.linalg.det(w) - 1.0) < 1e-9


def test_partial_coverage_still_within_goals():
    m, b, wt = samples(7, n=900, zmin=-0.5)  # the bottom quarter of directions never seen
    res = calfit.fit(m)
    assert res.accepted, res.reason
    off_pct, w_pct = errors(res.offset_mG, np.array(res.soft_iron), b, wt)
    assert off_pct <= 1.0 and w_pct <= 2.0
    assert 60.0 <= res.coverage_pct < 90.0


def test_noise_level_is_what_fitness_reports():
    m, _, _ = samples(8, noise=8.0)
    res = calfit.fit(m)
    assert res.accepted
    assert abs(res.fitness_mG - 8.0) <= 0.8


@pytest.mark.parametrize("zmin", [0.0, 0.4])
def test_one_sided_data_refused(zmin: float):
    m, _, _ = samples(9, n=800, zmin=zmin)
    res = calfit.fit(m)
    assert not res.accepted
    assert "coverage" in res.reason


def test_level_flight_log_refused():
    res = calfit.fit(level_only(3))
    assert not res.accepted and "coverage" in res.reason


def test_short_data_refused():
    m, _, _ = samples(10, n=60)
    res = calfit.fit(m)
    assert not res.accepted and "too few" in res.reason


def test_nan_and_saturated_refused():
    m, _, _ = samples(11)
    m[5, 1] = np.nan
    assert "NaN" in calfit.fit(m).reason
    m, _, _ = samples(11)
    m[7] = (32767.0, 100.0, 0.0)
    assert "saturated" in calfit.fit(m).reason


def test_bounds_refuse_a_field_far_from_earths():
    m, _, _ = samples(12)
    res = calfit.fit(m * 3.0)  # ~1,440 mG: not the Earth's field
    assert not res.accepted and "field strength" in res.reason


def test_duplicates_are_thinned_by_min_dist():
    m, _, _ = samples(13, n=400)
    still = np.repeat(m[:1], 600, axis=0)  # a board left still for a while
    res = calfit.fit(np.vstack([still, m]), min_dist=10.0)
    assert res.accepted and res.samples <= 401


def test_sectors_cover_the_sphere_equally():
    rng = np.random.default_rng(0)
    u = rng.normal(size=(200_000, 3))
    counts = np.bincount(calfit.sectors(u), minlength=calfit.SECTORS)
    assert counts.min() > 0.8 * counts.mean() and counts.max() < 1.2 * counts.mean()


def _write_tlog(path: Path, m: np.ndarray) -> None:
    from pymavlink.dialects.v20 import ardupilotmega as mavlink2

    from megafc.link.tlog import TlogWriter

    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    w = TlogWriter(path)
    for i, row in enumerate(m.astype(int)):
        msg = mavlink2.MAVLink_raw_imu_message(i * 20000, 0, 0, -1000, 0, 0, 0, int(row[0]),
                                               int(row[1]), int(row[2]), 0, 2500)
        w.write(msg.pack(mav), t=1.7e9 + i * 0.02)
        if i % 50 == 0:
            hb = mavlink2.MAVLink_heartbeat_message(2, 0, 0, 0, 3, 3)
            w.write(hb.pack(mav), t=1.7e9 + i * 0.02)
    w.close()


def test_csv_and_tlog_give_the_same_answer(tmp_path: Path):
    m, _b, _wt = samples(14)
    m = np.round(m)  # RAW_IMU carries whole mG
    save_csv(tmp_path / "s.csv", m)
    _write_tlog(tmp_path / "s.tlog", m)
    a, c = load(tmp_path / "s.csv"), load(tmp_path / "s.tlog")
    assert np.array_equal(a, c) and len(a) == len(m)
    ra, rc = calfit.fit(a), calfit.fit(c)
    assert ra.accepted and ra.as_dict() | {"fit_ms": 0} == rc.as_dict() | {"fit_ms": 0}


def test_unparsable_files(tmp_path: Path):
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,z\n1,2,3\n")
    with pytest.raises(SampleError, match="mx,my,mz"):
        load(bad)
    bad.write_text("mx,my,mz\n1,2,three\n")
    with pytest.raises(SampleError, match=":2:"):
        load(bad)
    junk = tmp_path / "junk.tlog"
    junk.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(SampleError):
        load(junk)


def megafc(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "megafc", *args], capture_output=True,
                          text=True, timeout=120, check=False)


def test_command_report_plot_and_exit_status(tmp_path: Path):
    m, b, wt = samples(15)
    save_csv(tmp_path / "good.csv", m)
    r = megafc("magcal", "--from", str(tmp_path / "good.csv"), "--report",
               str(tmp_path / "r.json"), "--plot", str(tmp_path / "r.png"))
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json.loads((tmp_path / "r.json").read_text())
    for key in ("offset_mG", "soft_iron", "fitness_mG", "field_mG", "samples", "coverage_pct",
                "accepted"):
        assert key in rep
    assert rep["accepted"] is True and rep["samples"] == 1000
    assert errors(rep["offset_mG"], np.array(rep["soft_iron"]), b, wt)[0] <= 1.0
    assert (tmp_path / "r.png").stat().st_size > 10_000

    save_csv(tmp_path / "level.csv", level_only(4))
    r = megafc("magcal", "--from", str(tmp_path / "level.csv"), "--json")
    assert r.returncode == 1
    rep = json.loads(r.stdout)
    assert rep["accepted"] is False and "coverage" in rep["reason"]

    (tmp_path / "bad.csv").write_text("hello\n")
    r = megafc("magcal", "--from", str(tmp_path / "bad.csv"), "--json")
    assert r.returncode == 1 and "unparsable" in json.loads(r.stdout)["reason"]

    assert megafc("magcal").returncode == 2
    assert megafc("magcal", "--from", str(tmp_path / "nope.csv")).returncode == 2
    assert megafc("magcal", "--from", str(tmp_path / "good.csv"), "--apply").returncode == 2


def test_field_strength_is_the_det_one_scale():
    # raw = S u + b with |u| = FIELD; W = S^-1 scaled to det 1 gives |W (raw - b)| =
    # FIELD * cbrt(det S): the strength the fit reports.
    m, _, _ = samples(16)
    res = calfit.fit(m)
    want = FIELD * np.linalg.det(distortion(16)[1]) ** (1.0 / 3.0)
    assert abs(res.field_mG - want) < 0.002 * FIELD
