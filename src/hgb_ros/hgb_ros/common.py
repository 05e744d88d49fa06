"""rclpy glue shared by the nodes: QoS of each stream, declared parameters,
``/diagnostics`` status and a main() that shuts down cleanly on SIGINT.

Only this module and the ``*_node`` modules import rclpy.
"""
from __future__ import annotations

import array
import ctypes
import functools
import os
import signal
import time
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, ParameterValue
from rcl_interfaces.msg import Parameter as ParameterMsg
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from hgb_core import interfaces
from hgb_core.cli_common import clip  # noqa: F401  (the nodes' echo of a bad input; one definition, in the core)
from hgb_core.interfaces import Stream
from hgb_core.probe_codec import plot_layout

OK, WARN, ERROR, STALE = (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR,
                          DiagnosticStatus.STALE)


def rclpy_types() -> SimpleNamespace:
    """Message classes of rclpy for the codec of :mod:`hgb_core.probe_codec`."""
    from builtin_interfaces.msg import Time
    from sensor_msgs.msg import PointCloud2, PointField
    from std_msgs.msg import Header
    return SimpleNamespace(PointCloud2=PointCloud2, PointField=PointField, Header=Header,
                           Time=Time, data=lambda b: b)


def qos(stream: Stream, subscriber: bool = False) -> QoSProfile:
    """The QoS profile of a stream (see :mod:`hgb_core.interfaces`).

    Subscribers of best-effort streams are best-effort, so they match reliable
    and best-effort publishers alike; subscribers of latched streams ask for
    TRANSIENT_LOCAL, which a TRANSIENT_LOCAL publisher serves (and only such
    publishers exist for those topics).
    """
    rel = ReliabilityPolicy.BEST_EFFORT if stream.qos == 'best_effort' else ReliabilityPolicy.RELIABLE
    dur = DurabilityPolicy.TRANSIENT_LOCAL if stream.qos == 'latched' else DurabilityPolicy.VOLATILE
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=stream.depth, reliability=rel,
                      durability=dur)


@dataclass(frozen=True)
class Param:
    """A declared parameter: name, default (its type is the parameter's), unit and
    description, and an optional closed range [lo, hi]."""

    name: str
    default: Any
    description: str
    lo: float | None = None
    hi: float | None = None
    read_only: bool = False

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(name=self.name, description=self.description,
                                read_only=self.read_only)
        if self.lo is not None:
            if isinstance(self.default, bool):
                pass
            elif isinstance(self.default, int):
                d.integer_range = [IntegerRange(from_value=int(self.lo), to_value=int(self.hi), step=0)]
                d.type = ParameterType.PARAMETER_INTEGER
            elif isinstance(self.default, float):
                d.floating_point_range = [FloatingPointRange(from_value=float(self.lo),
                                                             to_value=float(self.hi), step=0.0)]
                d.type = ParameterType.PARAMETER_DOUBLE
        return d


def declare(node, params: tuple[Param, ...]) -> dict[str, Any]:
    """Declare the parameters (values from YAML/overrides win) and return their values."""
    for p in params:
        node.declare_parameter(p.name, p.default, p.descriptor())
    return {p.name: node.get_parameter(p.name).value for p in params}


def float_array(values) -> array.array:
    """float64[] field value with rclpy's fast path (a memcpy, not a per-element copy)."""
    return array.array('d', np.ascontiguousarray(values, dtype=np.float64).tobytes())


def plot_message(columns: dict, names: tuple[str, ...]) -> Float64MultiArray:
    """A table's plottable copy (hgb_core.probe_codec.plot_layout): interfaces.PLOT_SLOTS
    mode slots of the ``names`` columns."""
    dims, data = plot_layout(columns, names, interfaces.PLOT_SLOTS)
    m = Float64MultiArray()
    m.layout.dim = [MultiArrayDimension(label=label, size=size, stride=stride) for label, size, stride in dims]
    m.data = float_array(data)
    return m


def setpoint_message(pressures_pa) -> Float64MultiArray:
    """The /hgb/injection/setpoint message: per-orifice absolute pressures (Pa)."""
    m = Float64MultiArray()
    m.layout.dim = [MultiArrayDimension(label='orifice', size=interfaces.N_ORIFICES,
                                        stride=interfaces.N_ORIFICES)]
    m.data = float_array(pressures_pa)
    return m


class Status:
    """Publishes one node's status on /diagnostics.

    ``update(level, message, **values)`` records the node's current state;
    ``problem(key, level, message)`` records a fault that stays on the status for
    ``hold`` seconds after it was last seen (a bad message, a refused command), so
    that a fault seen once is not overwritten by the next routine update; the
    published level is the worst of the state and the held problems.
    ``publish()`` (driven by a 1 Hz timer of the node) sends it, with the
    key/values as strings.
    """

    #: Longest message published (characters): echoes of bad input stay bounded.
    MAX_MESSAGE = 400

    def __init__(self, node, name: str, hardware_id: str = 'hgb_rig', hold: float = 10.0):
        self.node = node
        self.name = name
        self.hardware_id = hardware_id
        self.hold = float(hold)
        self.pub = node.create_publisher(DiagnosticArray, interfaces.DIAGNOSTICS.name,
                                         qos(interfaces.DIAGNOSTICS))
        self.level, self.message, self.values = OK, 'starting', {}
        self.problems: dict[str, tuple[int, str, float]] = {}
        self._timer = node.create_timer(1.0, self.publish)

    def update(self, level: int, message: str, **values) -> None:
        self.level, self.message = level, message
        self.values.update(values)

    def problem(self, key: str, level: int, message: str) -> None:
        """A fault (``key`` names its kind): held on the status for ``hold`` s."""
        self.problems[key] = (level, message, time.monotonic())

    def clear_problem(self, key: str) -> None:
        self.problems.pop(key, None)

    def current(self) -> tuple[int, str]:
        """(level, message) as published: the state and the problems still held."""
        now = time.monotonic()
        self.problems = {k: v for k, v in self.problems.items() if now - v[2] <= self.hold}
        level = max([self.level] + [v[0] for v in self.problems.values()])
        parts = [self.message] + [v[1] for v in self.problems.values()]
        return level, clip('; '.join(parts), self.MAX_MESSAGE)

    def publish(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.node.get_clock().now().to_msg()
        level, message = self.current()
        st = DiagnosticStatus(level=level, name=self.name, message=message, hardware_id=self.hardware_id)
        st.values = [KeyValue(key=k, value=clip(_fmt(v), self.MAX_MESSAGE)) for k, v in self.values.items()]
        arr.status = [st]
        self.pub.publish(arr)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f'{v:.6g}'
    return str(v)


#: glibc's mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
#: Blocks up to this size come from the heap of a node that holds its working set (bytes;
#: glibc's largest mmap threshold on 64-bit machines)
HELD_BLOCK_BYTES = 32 << 20


@functools.lru_cache(maxsize=None)
def _libc(name: str, *argtypes):
    """The C library's function ``name`` with its argument types, looked up once; None
    where the C library has none (not glibc)."""
    try:
        fn = getattr(ctypes.CDLL(None), name)
    except (OSError, AttributeError):
        return None
    fn.argtypes = list(argtypes)
    return fn


def hold_working_set(block_bytes: int = HELD_BLOCK_BYTES) -> bool:
    """Keep the memory of a node's periodic work resident: glibc serves blocks up to
    ``block_bytes`` from its heap instead of fresh mappings, and trims the heap only past
    4x that, so one update's temporaries are the next one's: the resident memory is the
    working set's high-water mark, flat, with no page faults an update (real-time ROS 2
    practice).  Without it, an identification's 11 MB of temporaries are mapped and
    unmapped every second, and a sampled RSS jumps 154 -> 165 MB.  False where the C
    library has no ``mallopt`` (not glibc) or refuses the values."""
    mallopt = _libc('mallopt', ctypes.c_int, ctypes.c_int)
    if mallopt is None:
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, block_bytes)) and bool(mallopt(_M_TRIM_THRESHOLD, 4 * block_bytes))


def trim_heap() -> bool:
    """Give the C library's free memory back to the system (glibc's ``malloc_trim``: the
    free pages inside every arena, not only the heap's top).  A node that allocates and
    frees in several threads (its own, DDS's) leaves free memory scattered in the arenas,
    which its resident size counts: sensor_node on the twin for 20 min grew 285 -> 300 MiB,
    of which one trim gave back 5.4 MB.  About 4 ms.  False where there is no
    ``malloc_trim`` (not glibc)."""
    malloc_trim = _libc('malloc_trim', ctypes.c_size_t)
    if malloc_trim is None:
        return False
    malloc_trim(0)
    return True


#: How often a node that trims its heap does it (s)
TRIM_PERIOD_S = 30.0


def trim_heap_periodically(node, period_s: float = TRIM_PERIOD_S) -> bool:
    """A timer on ``node`` that calls :func:`trim_heap` every ``period_s``, for a node
    whose resident memory should show what it holds (not for one that holds its working
    set, :func:`hold_working_set`).  False where the C library cannot trim."""
    if not trim_heap():
        return False
    node.create_timer(float(period_s), trim_heap)
    return True


#: Environment variables that set BLAS's threads: where one is set, a node leaves them be.
BLAS_THREAD_VARIABLES = ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')


def one_blas_thread() -> bool:
    """BLAS on one thread in this process, unless one of :data:`BLAS_THREAD_VARIABLES` is
    set (then as it says).  A node's matrices are small (a 24 x 24 eigenproblem, an SSI's
    SVD, the twin's modal blocks) and the nodes of a graph run side by side: BLAS's worker
    threads only spin beside them.  The twin graph for 30 s on 2 cores: 29.8-33.5 core-s
    with two threads, 23.5-24.9 with one, the same wall time.  True when it was limited."""
    if any(v in os.environ for v in BLAS_THREAD_VARIABLES):
        return False
    from threadpoolctl import threadpool_limits
    threadpool_limits(1, user_api='blas')
    return True


def own_context(prog: str, ros_args=(), domain_id: int | None = None, **init_kw) -> 'rclpy.Context':
    """A tool's own rclpy context, initialised with the tool's ``--ros-args ...`` (an
    enclave, remaps; :func:`hgb_core.cli_common.split_ros_args`) and, if given, a domain."""
    ctx = rclpy.Context()
    rclpy.init(args=[prog, *ros_args] if ros_args else None, context=ctx, domain_id=domain_id, **init_kw)
    return ctx


def run(make_node: Callable[[], Any], args=None, on_exit: Callable[[Any], None] | None = None) -> int:
    """Spin a node until SIGINT/SIGTERM or shutdown, then leave it in its safe state.

    An exception in a callback is logged and reported on /diagnostics (ERROR)
    and the node keeps spinning: bad input must not take the graph down.
    SIGINT and SIGTERM are handled here, not by rclpy, so that ``on_exit(node)``
    runs while the context is still up: it can still publish (e.g. the
    injection's safe setpoint) before the node is destroyed.
    Returns the process exit code (0 on a clean shutdown).
    """
    from rclpy.signals import SignalHandlerOptions
    one_blas_thread()
    stop = []

    def on_signal(signum, frame):
        stop.append(signum)

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, on_signal)
    node = None
    code = 0
    try:
        node = make_node()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop:
            try:
                executor.spin_once(timeout_sec=0.1)
            except (KeyboardInterrupt, ExternalShutdownException):
                raise
            except Exception as exc:  # noqa: BLE001 - report and keep running
                node.get_logger().error(f'callback failed: {type(exc).__name__}: {exc}')
                status = getattr(node, 'status', None)
                if isinstance(status, Status):
                    status.problem('callback', ERROR, f'callback failed: {type(exc).__name__}: {clip(exc, 200)}')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: BLE001 - a node that cannot start
        print(f'fatal: {type(exc).__name__}: {exc}', flush=True)
        code = 1
    finally:
        if node is not None:
            if on_exit is not None:
                try:
                    on_exit(node)
                except Exception as exc:  # noqa: BLE001 - still destroy the node
                    print(f'exit handler failed: {type(exc).__name__}: {exc}', flush=True)
                    code = 1
            node.destroy_node()
        rclpy.try_shutdown()
        # what is left is the interpreter's teardown, which puts the default handlers back
        # for Python's own: a second SIGINT or SIGTERM (the terminal's and the launcher's)
        # landing there would kill the process mid-exit (exit -2); ignored, they are not
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
    return code


class RateMeter:
    """Counts events and reports their rate over the last report period (1/s)."""

    def __init__(self):
        self.count = 0
        self._t = time.monotonic()

    def tick(self, n: int = 1) -> None:
        self.count += n

    def rate(self) -> float:
        now = time.monotonic()
        r = self.count / max(now - self._t, 1e-9)
        self.count, self._t = 0, now
        return r


def double_parameters(values: dict) -> list:
    """``rcl_interfaces/Parameter`` messages for a ``set_parameters`` request: each name
    with its float value (as hgb-campaign and the operator's page set the simulated rig's)."""
    return [ParameterMsg(name=k, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(v)))
            for k, v in values.items()]
