"""`megafc lab --connect`: a controller flown against `megafc sil --serve` over TCP."""

from __future__ import annotations

import json

from sil_server import megafc, sil_server


def test_lab_flies_a_sil_server() -> None:
    with sil_server(speedup=2.0) as url:
        r = megafc("lab", "--connect", url, "--trajectory", "hover", "--controller", "pid",
                   "--json", timeout=240)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["backend"] == "remote" and rep["feedback"] == "server truth"
    assert not rep["crashed"] and not rep["armed_at_end"]
    assert rep["touchdown_s"] is not None
    # 10 Hz truth frames through the Kalman filter: a hover within a few centimetres
    assert rep["position_rms_m"]["total"] < 0.05, rep["position_rms_m"]
    assert rep["setpoint_rate_hz"] > 80
    assert 1.5 < rep["realtime_factor"] < 2.5  # it ran at the server's pace


def test_connect_usage_errors() -> None:
    bad = megafc("lab", "--connect", "http://x")
    assert bad.returncode == 2 and "expected tcp:HOST:PORT" in bad.stderr
    gps = megafc("lab", "--connect", "tcp:127.0.0.1:1", "--feedback", "gps-ekf")
    assert gps.returncode == 2 and "gps-ekf" in gps.stderr
    nobody = megafc("lab", "--connect", "tcp:127.0.0.1:1", "--trajectory", "hover", timeout=120)
    assert nobody.returncode == 1 and nobody.stderr.startswith("megafc lab:")
    assert len(nobody.stderr.strip().splitlines()) == 1
