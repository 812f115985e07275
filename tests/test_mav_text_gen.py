"""The STATUSTEXT texts' flash encoding (telemetry/gen_text.py): every text, as the C decoder
(mav_txt_rom, through mav_text_add_rom in the native build) spells its encoded form out, is the
readable text written in mav_text.c / mav_setup.c; and the header the builds compiled is the
one the sources give now."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from megafc._fc import ffi, lib

ROOT = Path(__file__).resolve().parents[1]
TELEMETRY = ROOT / "firmware" / "src" / "telemetry"


def _gen():
    spec = importlib.util.spec_from_file_location("gen_text", TELEMETRY / "gen_text.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


gen = _gen()
TEXTS = gen.texts()


def decode(encoded: bytes, start: str = "") -> str:
    t = ffi.new("mav_text_t *")
    pre = start.encode()
    t.s[0:len(pre)] = pre
    t.n = len(pre)
    buf = ffi.new("char[]", encoded)
    lib.mav_text_add_rom(t, buf)
    return bytes(ffi.buffer(t.s, t.n)).decode("ascii")


def test_every_text_is_read() -> None:
    # 114 in mav_text.c, 44 in mav_setup.c: a line the parser missed would not compile (its
    # MAV_TX_ name would be missing), so this pins the parse, not the build.
    assert len(TEXTS) == 158


def test_header_is_current() -> None:
    assert (ROOT / "build" / "mavlink" / gen.HEADER).read_text() == gen.header_text()


@pytest.mark.parametrize("name,text", TEXTS, ids=[n for n, _ in TEXTS])
def test_decodes_to_source(name: str, text: str) -> None:
    # (a text longer than STATUSTEXT's 50 characters is cut there, as before the encoding)
    assert decode(gen.encode(text)) == text[:50]


def test_no_text_is_cut() -> None:
    # a text or part of one longer than STATUSTEXT's 50 characters reaches the ground cut off
    assert [name for name, text in TEXTS if len(text) > 50] == []


def test_codes_are_used() -> None:
    # the encoding is shorter than the text, and both kinds of code occur
    coded = b"".join(gen.encode(s) for _, s in TEXTS)
    assert len(coded) < sum(len(s) for _, s in TEXTS)
    assert any(gen.DICT_FIRST <= b < gen.PAIR_FIRST for b in coded)
    assert any(b >= gen.PAIR_FIRST for b in coded)


@pytest.mark.parametrize("name,text", [(n, s) for n, s in TEXTS if " " in s][:40])
def test_truncates_at_the_limit(name: str, text: str) -> None:
    # a text cut at MAV_TEXT_LEN, wherever the cut falls (inside a word or a character and its
    # space), keeps exactly what fits
    room = 50
    for used in range(max(0, room - len(text)), room + 1):
        out = decode(gen.encode(text), "x" * used)
        assert out == ("x" * used + text)[:room]


def test_tails_point_at_their_text() -> None:
    # a text that ends another is a pointer into it: the bytes from there decode to the text
    tails = gen.tails()
    assert tails  # e.g. "cleared" in "Signing key cleared"
    source = dict(TEXTS)
    for name, (host, k) in tails.items():
        assert host not in tails
        assert decode(gen.encode(source[host])[k:]) == source[name][:50]
