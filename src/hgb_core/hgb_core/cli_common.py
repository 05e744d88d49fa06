"""The command-line contract every hgb tool shares: a failure is one line on
stderr, never argparse's usage dump or a traceback, and its exit code says which:

====  ==========================================================================
0     done, and the result is good
1     done, and the result failed its check (a graph run off tolerance, a
      verdict against the paper) or the run was aborted (a campaign step)
2     bad input: an :class:`~hgb_core.errors.HgbError` (every error the toolkit
      raises on input), a file that cannot be read or written, out of memory
3     a bug: any other exception; its traceback is written to a log file, and
      the one line names that file
130   interrupted: Ctrl-C, SIGTERM or SIGHUP (the cleanup runs: nodes stopped, bags closed)
====  ==========================================================================

``guarded(prog, main, expected)`` is the one guard (``expected``: further
exception types to treat as bad input).
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import threading
import time
import traceback
import warnings
from pathlib import Path
from typing import Callable, Sequence

from .errors import CoreError, HgbError

#: The exit codes (the table above).
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_BUG, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class UsageError(CoreError):
    """Bad command-line input (exit code 2)."""


#: With this set in the environment, a tool checks its command line and exits 0 without
#: running (2, with the message, on a bad one): ``HGB_PARSE_ONLY=1 hgb-model study ...``.
PARSE_ONLY = 'HGB_PARSE_ONLY'


class Parser(argparse.ArgumentParser):
    """argparse, with its errors raised as UsageError for the tool's one-line message."""

    def error(self, message: str):
        raise UsageError(message)

    def parse_args(self, args=None, namespace=None):
        ns = super().parse_args(args, namespace)
        if os.environ.get(PARSE_ONLY):
            print(f'{self.prog}: command line accepted ({PARSE_ONLY} set: not run)', file=sys.stderr)
            raise SystemExit(EXIT_OK)
        return ns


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


def json_text(obj, default=None, **kw) -> str:
    """``json.dumps`` for a tool's ``--json`` (and the JSON files it writes): text strict
    parsers read (RFC 8259 has no NaN or Infinity): every non-finite number null,
    numpy scalars and arrays as numbers and lists; ``default`` turns other objects
    into JSON values first."""
    import json
    return json.dumps(_finite(obj, default), allow_nan=False, **kw)


def _finite(o, default=None):
    if o is None or isinstance(o, (str, int)):          # bool is an int
        return o
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _finite(v, default) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v, default) for v in o]
    if hasattr(o, 'tolist') and hasattr(o, 'dtype'):          # numpy scalars and arrays
        return _finite(o.tolist(), default)
    if default is not None:
        return _finite(default(o), default)
    raise TypeError(f'Object of type {type(o).__name__} is not JSON serializable')


def clip(text: str, n: int = 60) -> str:
    """``text`` cut to at most n characters, saying how long it was."""
    text = str(text)
    if len(text) <= n:
        return text
    tail = f'... ({len(text)} chars)'
    return text[:max(n - len(tail), 0)] + tail


def guarded(prog: str, main: Callable[[], int], expected: Sequence[type[BaseException]] = ()) -> int:
    """Run ``main()``; every failure becomes one line on stderr and the exit code of
    the module's table (bad input 2, a bug 3 with its traceback in a log, Ctrl-C 130).  Python warnings (numpy's RuntimeWarnings, a library's
    UserWarning) are caught and become one line at the end."""
    with warnings.catch_warnings(record=True) as caught, stops_as_interrupt():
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


#: The signals a tool takes as Ctrl-C: SIGTERM (systemd, ``kill``, a CI timeout,
#: ``subprocess.terminate()``) and SIGHUP (its terminal closed).
STOP_SIGNALS = ('SIGTERM', 'SIGHUP')


def stop_signals() -> tuple[signal.Signals, ...]:
    """SIGINT (Ctrl-C) and those of :data:`STOP_SIGNALS` this platform has: every signal a
    tool or node with its own handler stops on, after its cleanup."""
    return (signal.SIGINT, *(getattr(signal, name) for name in STOP_SIGNALS if hasattr(signal, name)))


@contextlib.contextmanager
def stops_as_interrupt():
    """While a tool runs (in the main thread), SIGTERM and SIGHUP raise KeyboardInterrupt as
    Ctrl-C does, so that its cleanup runs (nodes stopped, actuators safe, bags closed) and
    it exits 130; the handlers before are restored after."""
    old = {}
    if threading.current_thread() is threading.main_thread():
        for name in STOP_SIGNALS:
            sig = getattr(signal, name, None)
            if sig is not None:
                old[sig] = signal.signal(sig, signal.default_int_handler)
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def _guarded(prog: str, main: Callable[[], int], expected: Sequence[type[BaseException]] = ()) -> int:
    catch: tuple[type[BaseException], ...] = (HgbError, *expected)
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
    except Exception as exc:  # noqa: BLE001 - the contract: never a traceback on the terminal
        end_progress()
        where = write_traceback(prog, exc)
        print(f'{prog}: internal error (a bug; please report it with the log): {type(exc).__name__}: '
              f'{one_line(exc)}; traceback in {where}', file=sys.stderr)
        return EXIT_BUG
    return EXIT_BAD_INPUT


def log_dir() -> Path:
    """Where the tools write a bug's traceback: ROS's log folder (``$ROS_LOG_DIR``, else
    ``$ROS_HOME/log``, else ``~/.ros/log``)."""
    if os.environ.get('ROS_LOG_DIR'):
        return Path(os.environ['ROS_LOG_DIR'])
    home = Path(os.environ['ROS_HOME']) if os.environ.get('ROS_HOME') else Path.home() / '.ros'
    return home / 'log'


def write_traceback(prog: str, exc: BaseException) -> str:
    """Write ``exc``'s traceback to ``<log_dir>/<prog>-<time>-<pid>.traceback`` (the
    temporary folder when that one is not writable); the path written, or a reason."""
    text = ''.join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    name = f'{prog}-{time.strftime("%Y%m%d-%H%M%S")}-{os.getpid()}.traceback'
    import tempfile
    for folder in (log_dir(), Path(tempfile.gettempdir())):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / name
            path.write_text(f'{prog} {" ".join(sys.argv[1:])}\n{text}')
            return str(path)
        except OSError:
            continue
    return '(no writable log folder)'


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


def mass_at_angle_type(what: str, where: str, example: str, hi: float = 1e4, where_ok=lambda n: n >= 1,
                       positive: bool = False):
    """``type=`` for argparse: ``MASS@DEG,N`` (an unbalance or a trial mass at an angle in
    degrees on a plane or node ``where``) as (mass, angle, N): the mass finite in [0, hi]
    ((0, hi] when ``positive``), the angle finite, N an integer that ``where_ok`` accepts."""
    def parse(text: str) -> tuple[float, float, int]:
        try:
            mass, rest = text.split('@')
            angle, n = rest.split(',')
            m, d, k = float(mass), float(angle), int(n)
        except ValueError:
            raise argparse.ArgumentTypeError(f'malformed {what} {text!r} (MASS@DEG,{where}, e.g. {example})') from None
        if not (math.isfinite(m) and (m > 0 if positive else m >= 0) and m <= hi and math.isfinite(d)
                and where_ok(k)):
            raise argparse.ArgumentTypeError(f'{what} {text!r}: need {"0 <" if positive else "0 <="} MASS <= {hi:g}, '
                                             f'a finite angle (deg) and a valid {where}')
        return m, d, k
    parse.__name__ = what
    return parse


def interval_type(what: str, unit: str, lo_open: bool = False, names: tuple[str, str] = ('LO', 'HI')):
    """``type=`` for argparse: ``LO:HI`` (finite, ``0 <= LO < HI``; ``0 < LO`` with
    ``lo_open``) as a tuple of floats; ``unit`` and ``names`` say them in the messages."""
    a, b = names

    def parse(text: str) -> tuple[float, float]:
        try:
            lo, hi = (float(v) for v in text.split(':'))
        except ValueError:
            raise argparse.ArgumentTypeError(f'malformed {what} {text!r} ({a}:{b} in {unit})') from None
        if not (math.isfinite(lo) and math.isfinite(hi) and (lo > 0 if lo_open else lo >= 0) and lo < hi):
            raise argparse.ArgumentTypeError(f'{what} {text!r}: need finite {"0 <" if lo_open else "0 <="} {a} < {b} '
                                             f'({unit})')
        return lo, hi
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
