"""The AVR's hand-written fixed-point routines (flight/fxq.c: fxq_mul16, fxq_mul16_r,
fxq_to_f_k) give exactly what the C forms give, which the native build and its tests use: a
small image runs them on ~6,200 operand pairs (the edges and random ones) in simavr."""

from __future__ import annotations

import struct
import subprocess
from pathlib import Path

import pytest

from megafc.hil import harness

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "firmware" / "src"

_missing = harness.toolchain_missing()
pytestmark = pytest.mark.skipif(_missing is not None, reason=f"AVR toolchain absent: {_missing}")


@pytest.fixture(scope="module")
def result(tmp_path_factory: pytest.TempPathFactory) -> dict[str, int]:
    harness.build()  # the harness binary
    elf = tmp_path_factory.mktemp("fxq") / "fxq_check.elf"
    subprocess.run(["avr-gcc", "-mmcu=atmega2560", "-DF_CPU=16000000UL", "-Os", "-std=c99",
                    "-Wall", "-Wextra", "-Werror", f"-I{SRC}",
                    str(ROOT / "tests" / "avr" / "fxq_check.c"), str(SRC / "flight" / "fxq.c"),
                    "-lm", "-o", str(elf)], check=True)
    h = harness.Hil(elf=elf)
    try:
        raw = b""
        for _ in range(60):  # ~10 M cycles are enough; bounded
            h.run(1_000_000)
            raw = h.peek("fxq_check_result", 26)
            if struct.unpack_from("<I", raw, 0)[0] == 0x600D:
                break
    finally:
        h.close()
    done, pairs, bad_mul, bad_mul_r, bad_to_f, first_a, first_b = struct.unpack("<5Iih", raw)
    return {"done": done, "pairs": pairs, "bad_mul": bad_mul, "bad_mul_r": bad_mul_r,
            "bad_to_f": bad_to_f, "first_a": first_a, "first_b": first_b}


def test_the_image_ran_every_pair(result: dict[str, int]) -> None:
    assert result["done"] == 0x600D and result["pairs"] == 17 * 11 + 6000, result


def test_mul16_routines_equal_the_c_forms(result: dict[str, int]) -> None:
    assert result["bad_mul"] == 0 and result["bad_mul_r"] == 0, result


def test_q_to_float_equals_ldexpf(result: dict[str, int]) -> None:
    assert result["bad_to_f"] == 0, result
