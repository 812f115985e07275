"""AVR cost of the on-board magnetometer calibration: the real image in simavr, the vehicle
turned by hand (scenario.handheld) through the virtual AK8963, MAV_CMD_DO_START_MAG_CAL sent
over the UART as a ground station would, per-tick cycles counted from the command until the
stepped solve has finished. Also the fit it reached, against the plant's true distortion."""

from __future__ import annotations

import struct

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from megafc.plant import ImuConfig, Quadrotor, SensorConfig, get_preset
from megafc.scenario.handheld import Handheld, true_calibration
from megafc.scenario.lockstep import MAG_PERIOD_US, TICK_US


def measure(limit_s: float = 150.0) -> dict[str, object]:
    from megafc.hil import harness
    from megafc.hil.backend import HilBackend

    if "compass.cal_run.state" not in harness.load_layout():
        return {"state": "not in this AVR image (build it with make firmware "
                         "AVR_ONBOARD_MAGCAL=1)"}

    sensors = SensorConfig(imu=ImuConfig(model="mpu9250"))
    plant = Quadrotor(get_preset("thesis"), np.random.default_rng(1), sensors=sensors)
    hand = Handheld()
    backend = HilBackend()
    backend.boot("mpu9250", sensors.mag.asa)
    h = backend._hil()
    t_us = next_mag = 0
    started = False
    state = 0
    try:
        while t_us < limit_s * 1e6:
            t_us += TICK_US
            hand.move(plant, t_us * 1e-6)
            new_mag = t_us >= next_mag
            if new_mag:
                next_mag += MAG_PERIOD_US
            mpu, mag, adc = plant.sensor_bytes(mag=new_mag)
            backend.tick(t_us, mpu, mag, adc, (1500, 1500, 1000, 1500, 1000))
            if not started and t_us >= 3_200_000:
                backend._send(backend._gcs.command_long_encode(
                    1, 0, mavlink2.MAV_CMD_DO_START_MAG_CAL, 0, 0, 0, 0, 0, 0, 0, 0))
                backend.tick(t_us, mpu, None, adc, (1500, 1500, 1000, 1500, 1000))
                h.stats_reset()
                started = True
                t0 = t_us
            if started and t_us % 100_000 == 0:
                state = h.fc_uint("compass.cal_run.state")
                if state in (3, 4):  # MAGCAL_SUCCESS / MAGCAL_FAILED
                    break
        st = h.stats()
        n = h.fc_uint("compass.cal_run.n")
        res = struct.unpack("<11f", h.fc_bytes("compass.cal_run.res"))
    finally:
        backend.close()
    tc = true_calibration(sensors.mag)
    ofs = np.array(res[0:3])
    w6 = res[3:9]
    w = np.array([[w6[0], w6[3], w6[4]], [w6[3], w6[1], w6[5]], [w6[4], w6[5], w6[2]]])
    wt = np.array(tc["soft_iron"])
    return {
        "state": {3: "success", 4: "failed"}.get(state, f"unfinished ({state})"),
        "seconds": round((t_us - t0) * 1e-6, 2),
        "samples": n,
        "ticks": int(st["ticks"]), "tick_max": int(st["tick_max"]),
        "tick_mean": float(st["tick_mean"]), "overruns": int(st["overruns"]),
        "offset_err_pct": round(100 * float(np.linalg.norm(ofs - tc["offset_mG"]))
                                / tc["field_mG"], 3),
        "soft_iron_err_pct": round(100 * float(np.linalg.norm(w - wt) / np.linalg.norm(wt)), 3),
        "fitness_mG": round(res[10], 3), "field_mG": round(res[9], 2),
    }


if __name__ == "__main__":
    import json

    print(json.dumps(measure(), indent=2))
