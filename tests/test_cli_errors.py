"""Every user error: one line on stderr, exit status 2, no traceback, before any work starts
(no flight flown, no link opened: tcp:127.0.0.1:9 would refuse, and a flight takes seconds)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from sil_server import megafc

ROOT = Path(__file__).resolve().parents[1]
NOLINK = "tcp:127.0.0.1:9"

CASES = [
    ("sil --param NOPE=1", "NOPE: no such parameter"),
    ("sil --param RATE_RP_P=99", "out of range 0..20"),
    ("sil --param RATE_RP_P=nan", "not a finite number"),
    ("sil --param RATE_RP_P", "expected NAME=VALUE"),
    ("hil --param RATE_RP_P=99", "out of range"),
    ("hil --param NOPE=1", "no such parameter"),
    ("sil --seed -1", "seed"),
    ("sil --seed x", "not an integer"),
    ("sil --duration inf", "not a finite number"),
    ("sil --duration -5", "must be > 0"),
    ("sil --duration nan", "not a finite number"),
    ("sil --speedup -1 --serve tcp:127.0.0.1:0", "must be >= 0"),
    ("sil --realtime", "--realtime only with --serve"),
    ("sil --speedup 2", "--speedup only with --serve"),
    ("sil --out udp:127.0.0.1:14550", "--out only with --serve"),
    ("sil --serve udp:127.0.0.1:5760", "expected tcp:HOST:PORT"),
    ("sil --serve tcp:127.0.0.1:0 --start-now", "--start-now needs --pilot scenario"),
    ("sil --serve tcp:127.0.0.1:0 --json", "--json only for a flight"),
    ("sil --serve tcp:127.0.0.1:0 --duration 5", "needs --pilot scenario"),
    ("sil --serve tcp:127.0.0.1:5760 --out tcp:x:1", "expected udp:HOST:PORT"),
    ("sil --report /proc/nope/r.json", "cannot write"),
    ("sil --plot /proc/nope/p.png", "cannot write"),
    ("sil --plot /tmp", "is a directory"),
    ("sil --scenario nope", "invalid choice"),
    (f"params -c {NOLINK} set X 1e39", "does not fit a 32-bit float"),
    (f"params -c {NOLINK} set ACC_TRIM_X -inf", "not a finite number"),
    (f"params -c {NOLINK} set ACC_TRIM_X nan", "not a finite number"),
    (f"params -c {NOLINK} set ABCDEFGHIJKLMNOPQ 1", "17 characters"),
    (f"params -c {NOLINK} get ÄNGLE_MAX", "only letters, digits and _"),
    (f"params -c {NOLINK} load /nonexistent.parm", "no such file"),
    (f"params -c {NOLINK} load /bin/sh", "not a text file"),
    (f"params -c {NOLINK} diff /nonexistent.parm", "no such file"),
    (f"params -c {NOLINK} save /proc/nope/p.parm", "cannot write"),
    ("params list", "required: --connect"),
    (f"params -c {NOLINK} --timeout -1 list", "timeout"),
    (f"telemetry -c {NOLINK} --log /proc/nope/t.tlog", "cannot write"),
    (f"telemetry -c {NOLINK} --duration inf", "not a finite number"),
    (f"arm -c {NOLINK} --timeout nan", "not a finite number"),
    ("plot /nonexistent.tlog --out /tmp/x.png", "no such file"),
    ("plot /bin/sh --out /proc/nope/x.png", "cannot write"),
    ("bench --runs 0", "must be in 1.."),
    ("nosuchcommand", "invalid choice"),
]


@pytest.mark.parametrize(("argv", "says"), CASES, ids=[c[0] for c in CASES])
def test_user_error_is_one_line_and_exit_2(argv: str, says: str):
    r = megafc(*argv.split(), timeout=30)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert says in lines[0], lines[0]
    assert lines[0].startswith("megafc")


def test_bad_parameter_file_is_a_user_error(tmp_path: Path):
    f = tmp_path / "bad.parm"
    f.write_text("ANGLE_MAX 30\nRATE_RP_P abc\n")
    r = megafc("params", "-c", NOLINK, "load", str(f))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "bad.parm:2" in r.stderr and "not a number" in r.stderr


def test_negative_values_need_no_double_dash():
    from megafc.cli import build_parser

    args = build_parser().parse_args(["params", "-c", NOLINK, "set", "ACC_TRIM_X", "-1e-3"])
    assert args.value == -1e-3


def test_connect_is_accepted_after_the_operation():
    from megafc.cli import build_parser

    p = build_parser()
    for argv in (["params", "-c", NOLINK, "--json", "list"],
                 ["params", "list", "-c", NOLINK, "--json"],
                 ["params", "list", "--connect", NOLINK, "--timeout", "3"]):
        args = p.parse_args(argv)
        assert args.connect == NOLINK and args.op == "list", argv
    assert p.parse_args(["params", "list", "-c", NOLINK, "--timeout", "3"]).timeout == 3.0
    assert p.parse_args(["params", "--timeout", "4", "list", "-c", NOLINK]).timeout == 4.0


def test_version_and_help_show_defaults_and_names():
    r = megafc("--version")
    assert r.returncode == 0 and r.stdout.startswith("megafc ")
    r = megafc("sil", "--help")
    assert r.returncode == 0
    assert "hover, steps, gusts, battery" in r.stdout and "thesis, q450" in r.stdout
    assert "(default: 1)" in r.stdout and "(default: mpu9250)" in r.stdout
    from megafc.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for cmd in sub.choices:  # every subcommand, those added later too
        r = megafc(cmd, "--help")
        assert r.returncode == 0 and "`" not in r.stdout, cmd


def test_flash_without_a_board_says_what_to_do_and_exits():
    r = subprocess.run(["sh", str(ROOT / "firmware" / "flash.sh"), "/dev/ttyNOBOARD", "x.hex"],
                       capture_output=True, text=True, timeout=20, check=False)
    assert r.returncode == 2
    assert "no serial port /dev/ttyNOBOARD" in r.stderr and "PORT=" in r.stderr


def test_make_help_is_not_cut_off():
    r = subprocess.run(["make", "-s", "-C", str(ROOT), "help"], capture_output=True, text=True,
                       timeout=20, check=False)
    assert r.returncode == 0
    assert r.stdout.rstrip().endswith("installed editable."), r.stdout


def test_real_time_factor_keeps_a_decimal_below_10x():
    from megafc.scenario.report import speed_text

    assert speed_text(0.6) == "0.6x" and speed_text(0.64) == "0.6x"
    assert speed_text(9.94) == "9.9x" and speed_text(102.4) == "102x"
    assert speed_text(None) == "-"
