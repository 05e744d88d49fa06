"""The command-line contract every hgb tool shares: bad input is one line on
stderr and exit code 2, never argparse's usage dump or a traceback.

``guarded(prog, main, expected)`` is the one guard: the tool's own errors
(``expected``: UsageError and the libraries' input errors) print their message;
anything else (a bug, an exhausted resource, an OS error writing a file) prints
its type and message on one line too, so a user never sees a traceback and a
script always gets exit code 2 for a run that did not produce its result.
"""
from __future__ import annotations

import argparse
import math
import sys
import warnings
from typing import Callable, Sequence

from .errors import CoreError


class UsageError(CoreError):
    """Bad command-line input (exit code 2)."""


class Parser(argparse.ArgumentParser):
    """argparse, with its errors raised as UsageError for the tool's one-line message."""

    def error(self, message: str):
        raise UsageError(message)


def split_ros_args(argv: Sequence[str] | None) -> tuple[list[str], list[str]]:
    """(the tool's own arguments, the ROS arguments): as rclpy reads a command line,
    ``--ros-args`` starts ROS's (remaps, ``-p``, ``--params-file``, ``--enclave``) and a
    lone ``--`` ends them.  The ROS part keeps its ``--ros-args`` (empty when absent),
    ready for ``rclpy.init(args=[prog, *ros])``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--ros-args' not in argv:
        return argv, []
    i = argv.index('--ros-args')
    j = argv.index('--', i) if '--' in argv[i:] else len(argv)
    return argv[:i] + argv[j + 1:], argv[i:j]


ROS_ARGS_HELP = 'Everything from --ros-args (to a lone --) goes to ROS: remaps, -p NAME:=VALUE, --enclave ENCLAVE.'

_PROGRESS = {'open': False}


def progress_line(text: str) -> None:
    """Show progress on stderr, overwriting the previous progress line; the line is
    ended (a newline) by :func:`end_progress`, which :func:`guarded` calls before any
    message and at the end, so an error is never glued to a progress text."""
    print('\r' + text, end='', file=sys.stderr, flush=True)
    _PROGRESS['open'] = True


def end_progress() -> None:
    """End an open progress line with a newline."""
    if _PROGRESS['open']:
        print(file=sys.stderr, flush=True)
        _PROGRESS['open'] = False


def clip(text: str, n: int = 60) -> str:
    """``text`` cut to at most n characters, saying how long it was."""
    text = str(text)
    if len(text) <= n:
        return text
    tail = f'... ({len(text)} chars)'
    return text[:max(n - len(tail), 0)] + tail


def guarded(prog: str, main: Callable[[], int], expected: Sequence[type[BaseException]] = ()) -> int:
    """Run ``main()``; every failure becomes one line on stderr and exit code 2
    (Ctrl-C: one line and 130).  Python warnings (numpy's RuntimeWarnings, a library's
    UserWarning) are caught and become one line at the end."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('default')
        for quiet in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
            warnings.filterwarnings('ignore', category=quiet)      # the libraries' business, not the user's
        code = _guarded(prog, main, expected)
    end_progress()
    if caught:
        first = caught[0]
        more = f' (and {len(caught) - 1} more)' if len(caught) > 1 else ''
        print(f'{prog}: warning: {first.category.__name__}: {one_line(first.message, 160)}{more}', file=sys.stderr)
    return code


def _guarded(prog: str, main: Callable[[], int], expected: Sequence[type[BaseException]] = ()) -> int:
    catch: tuple[type[BaseException], ...] = (UsageError, *expected)
    try:
        return main()
    except catch as exc:
        end_progress()
        print(f'{prog}: error: {one_line(exc)}', file=sys.stderr)
    except KeyboardInterrupt:
        end_progress()
        print(f'{prog}: interrupted', file=sys.stderr)
        return 130
    except MemoryError:
        end_progress()
        print(f'{prog}: error: out of memory (reduce the problem size)', file=sys.stderr)
    except OSError as exc:
        end_progress()
        where = f' {exc.filename}' if getattr(exc, 'filename', None) else ''
        print(f'{prog}: error: cannot access{where}: {exc.strerror or one_line(exc)}', file=sys.stderr)
    except Exception as exc:  # noqa: BLE001 - the contract: never a traceback
        end_progress()
        print(f'{prog}: error: {type(exc).__name__}: {one_line(exc)}', file=sys.stderr)
    return 2


def one_line(exc: BaseException | Warning | str, limit: int = 300) -> str:
    text = ' '.join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= limit else text[:limit - 3] + '...'


def finite(text: str, what: str = 'value', lo: float | None = None, hi: float | None = None) -> float:
    """A finite number within [lo, hi] from the command line (argparse ``type=``)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'malformed {what} {text!r} (a number)') from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f'{what} {text!r} is not a finite number')
    if lo is not None and v < lo:
        raise argparse.ArgumentTypeError(f'{what} {v:g} is below {lo:g}')
    if hi is not None and v > hi:
        raise argparse.ArgumentTypeError(f'{what} {v:g} is above {hi:g}')
    return v


def finite_type(what: str, lo: float | None = None, hi: float | None = None):
    """``type=`` for argparse: a finite number in [lo, hi]."""
    def parse(text: str):
        return finite(text, what, lo, hi)
    parse.__name__ = what
    return parse


def writable_file(path: str, option: str) -> str:
    """Check, before any work, that a tool can write ``path`` (its folder exists or can
    be made, and a file can be created there); UsageError naming ``option`` otherwise."""
    import os
    p = os.path.abspath(path)
    if os.path.isdir(p):
        raise UsageError(f'{option} {path} is a directory, a file was expected')
    existed = os.path.exists(p)
    try:
        os.makedirs(os.path.dirname(p), exist_ok=True)
        with open(p, 'a'):
            pass
    except OSError as exc:
        raise UsageError(f'{option} {path}: cannot write there ({exc.strerror or exc})') from None
    if not existed:
        os.remove(p)
    return path


def writable_dir(path: str, option: str) -> str:
    """Check, before any work, that a tool can write into the folder ``path`` (made if
    need be); UsageError naming ``option`` otherwise."""
    import os
    import tempfile
    try:
        os.makedirs(path, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise UsageError(f'{option} {path}: cannot write there ({exc.strerror or exc})') from None
    return path


def add_measured_mode(parser: argparse.ArgumentParser) -> None:
    """``--measured-mode``: which member of a split pair a measured frequency stands for
    (hgb_core.modal.measured_mode), the one option of every command that compares
    with Tables 3-4."""
    from .modal import DEFAULT_MEASURED_MODE, MEASURED_MODES
    parser.add_argument('--measured-mode', choices=MEASURED_MODES, default=DEFAULT_MEASURED_MODE,
                        help='the mode a measured frequency is compared with: the nearest of either whirl, or the '
                             'nearest forward or backward one (default %(default)s: docs/fidelity.md)')
