"""The command line's rules for user errors, in one place for every `megafc` subcommand.

Rule: a user error is one line on stderr (`megafc CMD: what is wrong`) and exit status 2,
found before any work starts. Three tools give that:

- `Parser` (the class of every megafc parser and subparser): argparse errors are one line (no
  usage block), negative numbers such as `-inf` or `-1e-3` are values, not options, and help
  shows defaults and no Markdown backticks.
- The `type=` helpers below (`duration`, `seed`, `param_name`, `output_file`, ...): they check
  a value while the command line is parsed.
- `UsageError`: raised by a handler for a check that needs several options together (e.g.
  `--realtime` without `--serve`) before it starts its work; `megafc.cli.main` prints it the
  same way and returns 2.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

FLOAT32_MAX = 3.4028234663852886e38
PARAM_NAME_LEN = 16  # MAVLink's param_id: 16 characters, no terminator when full
_PARAM_NAME = re.compile(r"^[A-Z0-9_]+$")

# A value that starts with "-" is a number when it reads as one (argparse's own pattern knows
# only "-5" and "-.5"): "-inf", "-1e-3" and "-2.5E2" are values.
_NEGATIVE_NUMBER = re.compile(
    r"^-(\d+\.?\d*([eE][-+]?\d+)?|\.\d+([eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE)


class UsageError(Exception):
    """A user error found after parsing (options that do not go together); exit status 2."""


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions as written (minus Markdown backticks); "(default: X)" where X says
    something."""

    def _format_text(self, text: str) -> str:
        return super()._format_text(text.replace("`", ""))

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        d = action.default
        if ("%(default)" not in text and "default" not in text and d is not None
                and d is not False and d != [] and d is not argparse.SUPPRESS
                and action.option_strings):
            text += " (default: %(default)s)"
        return text.replace("`", "")


class Parser(argparse.ArgumentParser):
    """argparse with megafc's error rule: one line, exit status 2."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        # argparse's own formatters (asked for by name in some modules) become megafc's, which
        # is a RawDescriptionHelpFormatter too
        if kwargs.get("formatter_class") in (None, argparse.HelpFormatter,
                                             argparse.RawDescriptionHelpFormatter):
            kwargs["formatter_class"] = HelpFormatter
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        fail(self.prog, message)


def fail(prog: str, message: str) -> NoReturn:
    print(f"{prog}: {one_line(message)}", file=sys.stderr)
    raise SystemExit(2)


def one_line(text: str) -> str:
    return " ".join(str(text).split())


def ascii_text(text: str) -> str:
    """Printable ASCII only (others as '?'): text from a peer is never printed raw."""
    return "".join(c if " " <= c <= "~" else "?" for c in text)


def add_subcommands(parser: argparse.ArgumentParser, **kwargs: Any) -> Any:
    """Subparsers of the megafc kind (the same one-line error rule)."""
    return parser.add_subparsers(parser_class=Parser, **kwargs)


def repeat_options(parent: argparse.ArgumentParser,
                   children: Sequence[argparse.ArgumentParser]) -> None:
    """Accept the parent's options after a sub-operation too (`params list -c URL` as well as
    `params -c URL list`). Copies every optional action of the parent (but -h) to each child
    with a suppressed default, so a value given before the operation is kept; a required one
    is checked after parsing by `check_required`."""
    required: list[tuple[str, str]] = list(parent.get_default("_required_anywhere") or [])
    for action in parent._actions:
        if not action.option_strings or isinstance(action, argparse._HelpAction):
            continue
        if action.required:
            action.required = False
            required.append((action.option_strings[0], action.dest))
        for child in children:
            kwargs: dict[str, Any] = {"dest": action.dest, "default": argparse.SUPPRESS,
                                      "help": argparse.SUPPRESS}
            if isinstance(action, argparse._StoreTrueAction):
                kwargs["action"] = "store_true"
            elif isinstance(action, argparse._StoreAction):
                kwargs.update(type=action.type, metavar=action.metavar, choices=action.choices,
                              nargs=action.nargs)
            elif isinstance(action, argparse._AppendAction):
                kwargs.update(action="append", type=action.type, metavar=action.metavar)
            else:
                continue
            child.add_argument(*action.option_strings, **kwargs)
    parent.set_defaults(_required_anywhere=required)


def check_required(args: argparse.Namespace) -> None:
    """The options `repeat_options` made optional must still be given somewhere."""
    missing = [opt for opt, dest in getattr(args, "_required_anywhere", [])
               if getattr(args, dest, None) is None]
    if missing:
        raise UsageError(f"the following arguments are required: {', '.join(missing)}")


# ---- type= helpers -----------------------------------------------------------------------
def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def finite_float(text: str) -> float:
    x = _number(text)
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return x


def float32(text: str) -> float:
    """A finite number that fits a 32-bit float (what MAVLink carries)."""
    x = finite_float(text)
    if abs(x) > FLOAT32_MAX:
        raise argparse.ArgumentTypeError(f"{text!r} does not fit a 32-bit float "
                                         f"(|x| <= {FLOAT32_MAX:.4g})")
    return x


def bounded_float(lo: float, hi: float, lo_open: bool = False, what: str = "value"
                  ) -> Callable[[str], float]:
    """A type for a finite number in [lo, hi] ((lo, hi] with lo_open)."""

    def check(text: str) -> float:
        x = finite_float(text)
        if x < lo or x > hi or (lo_open and x == lo):
            low = f"> {lo:g}" if lo_open else f">= {lo:g}"
            raise argparse.ArgumentTypeError(f"{what} {text!r} must be {low} and <= {hi:g}")
        return x

    check.__name__ = what.replace(" ", "_")
    return check


# Seconds: more than a day of simulated flight or of telemetry is a typo, not a plan.
duration = bounded_float(0.0, 86400.0, lo_open=True, what="duration")
speedup = bounded_float(0.0, 10000.0, what="speedup")
timeout = bounded_float(0.0, 3600.0, lo_open=True, what="timeout")


def bounded_int(lo: int, hi: int, what: str = "value") -> Callable[[str], int]:
    def check(text: str) -> int:
        try:
            n = int(text, 0)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} {text!r} is not an integer") from None
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"{what} {text!r} must be in {lo}..{hi}")
        return n

    check.__name__ = what.replace(" ", "_")
    return check


seed = bounded_int(0, 2**32 - 1, what="seed")
positive_int = bounded_int(1, 1_000_000, what="count")


def param_name(text: str) -> str:
    """A MAVLink parameter name: 1..16 characters of A-Z, 0-9 and _ (case is folded)."""
    name = text.strip().upper()
    if not name.isascii() or not _PARAM_NAME.match(name):
        raise argparse.ArgumentTypeError(
            f"parameter name {ascii_text(text)!r}: only letters, digits and _ are allowed")
    if len(name) > PARAM_NAME_LEN:
        raise argparse.ArgumentTypeError(
            f"parameter name {name!r} has {len(name)} characters; MAVLink allows "
            f"{PARAM_NAME_LEN}")
    return name


def output_file(text: str) -> Path:
    """A file this process can write, checked now by opening it (permissions alone do not
    tell: root passes every access check), before a flight or a download whose result would
    otherwise be lost. Missing folders are created, as the writers would."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a directory")
    existed = path.exists()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("ab"):
            pass
    except OSError as e:
        raise argparse.ArgumentTypeError(f"{text}: cannot write it ({e.strerror})") from None
    if not existed:
        path.unlink()
    return path


def input_file(text: str) -> Path:
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text}: not a regular file")
    if not os.access(path, os.R_OK):
        raise argparse.ArgumentTypeError(f"{text}: not readable")
    return path


def text_file(text: str) -> Path:
    """An existing, readable, UTF-8 text file (a binary file is a user error)."""
    path = input_file(text)
    data = path.read_bytes()
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        raise argparse.ArgumentTypeError(f"{text}: not a text file") from None
    if b"\0" in data:
        raise argparse.ArgumentTypeError(f"{text}: not a text file")
    return path


def choices_help(what: str, names: Sequence[str]) -> str:
    return f"{what}: {', '.join(names)}"
