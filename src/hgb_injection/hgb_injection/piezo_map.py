"""hgb-piezo-map: measure one actuator's piezo map on the rig and write it to the
injection node's calibration table.

    hgb-piezo-map --orifice 2 --voltages 0:120:10 [--settle 1.0] [--dwell 2.0]
                  [--supply-limit 851325] [--write src/hgb_bringup/config/rig.yaml] [--plot DIR] [--json]
                  [--domain-id N] [--ros-args ...]

With injection_node active and not held, it steps the orifice's piezo voltage
(the node's ``piezo.test_voltage``: the other actuators safe, the strategy none),
waits ``--settle`` s at each step, averages the orifice's measured pressure
(``/hgb/pressure/orifice_N``) over ``--dwell`` s, and stops early when the pressure
passes ``--supply-limit`` or the supervisor takes the injection (``hold_by``).  The
test voltage is cleared on every exit path.  The points are fitted with a
monotone cubic in V (least squares); the fit, its residuals and the table
(``piezo.table_pressure``, ``piezo.table_voltage``) are printed, and ``--write``
puts the table into a graph parameter file's ``injection_node`` section (its
other lines kept as they are).  The node reads the table at start: restart it.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import numpy as np

from hgb_core import interfaces as itf
from hgb_core.cli_common import ROS_ARGS_HELP, Parser, UsageError, finite_type, guarded, json_text, split_ros_args
from hgb_core.provenance import provenance
from hgb_core.state import InjectionState, StateError, decode

TABLE_POINTS = 25          # the node interpolates linearly: 25 rows keep that within 0.3 % of a smooth map


def voltages_arg(text: str) -> np.ndarray:
    try:
        lo, hi, step = (float(v) for v in text.split(':'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'malformed --voltages {text!r} (LO:HI:STEP in V)') from None
    if not (np.isfinite([lo, hi, step]).all() and step > 0 and hi > lo and (hi - lo) / step <= 200):
        raise argparse.ArgumentTypeError(f'--voltages {text!r}: need LO < HI, STEP > 0, at most 200 steps')
    return np.arange(lo, hi + step / 2, step)


def fit_map(volts, pressures, degree: int = 3) -> dict:
    """A monotone map p(V) through the measured points: least-squares polynomial of
    ``degree`` (lower when there are few points), its residuals (Pa), and the table the
    node takes (pressure strictly increasing, :data:`TABLE_POINTS` voltages)."""
    v, p = np.asarray(volts, float), np.asarray(pressures, float)
    ok = np.isfinite(v) & np.isfinite(p)
    v, p = v[ok], p[ok]
    if v.size < 2:
        raise UsageError('fewer than 2 measured points: nothing to fit')
    deg = int(min(degree, v.size - 1))
    poly = np.polynomial.Polynomial.fit(v, p, deg)
    res = p - poly(v)
    grid = np.linspace(v.min(), v.max(), TABLE_POINTS)
    table_p = np.maximum.accumulate(poly(grid))
    keep = np.r_[True, np.diff(table_p) > 1e-6 * max(abs(table_p).max(), 1.0)]   # strictly increasing rows only
    return {'degree': deg, 'coefficients': [float(c) for c in poly.convert().coef],
            'residual_rms_pa': float(np.sqrt(np.mean(res ** 2))), 'residual_max_pa': float(np.abs(res).max()),
            'table_voltage': [round(float(x), 4) for x in grid[keep]],
            'table_pressure': [round(float(x), 1) for x in table_p[keep]],
            'points': [{'voltage_v': float(a), 'pressure_pa': float(b), 'residual_pa': float(r)}
                       for a, b, r in zip(v, p, res)]}


def write_tables(path: Path, table_pressure, table_voltage) -> None:
    """Set ``piezo.table_pressure``/``piezo.table_voltage`` in the ``injection_node``
    section of a parameter file, keeping every other line (comments included)."""
    text = path.read_text()
    m = re.search(r'^injection_node:\s*\n(?:[ \t]+.*\n|\s*\n)*', text, re.M)
    if m is None:
        raise UsageError(f'{path}: no injection_node section')
    sect = m.group(0)
    indent = re.search(r'^([ \t]+)ros__parameters:', sect, re.M)
    if indent is None:
        raise UsageError(f'{path}: the injection_node section has no ros__parameters')
    pad = indent.group(1) * 2
    new = sect
    for key, values in (('piezo.table_pressure', table_pressure), ('piezo.table_voltage', table_voltage)):
        line = f'{pad}{key}: [{", ".join(repr(float(x)) for x in values)}]   # hgb-piezo-map, {time.strftime("%Y-%m-%d")}'
        if re.search(rf'^[ \t]+{re.escape(key)}:.*$', new, re.M):
            new = re.sub(rf'^[ \t]+{re.escape(key)}:.*$', line, new, count=1, flags=re.M)
        else:
            new = re.sub(r'^([ \t]+ros__parameters:.*\n)', lambda mm: mm.group(1) + line + '\n', new, count=1,  # noqa: B023 - called at once, in the loop
                         flags=re.M)
    path.write_text(text[:m.start()] + new + text[m.end():])


class Session:
    """The tool's view of the graph: the orifice's pressure, the injection node's state
    (its latched ``/hgb/injection/state``), and its parameter service (own rclpy context)."""

    def __init__(self, orifice: int, domain_id: int | None, ros_args=()):
        import rclpy
        from rcl_interfaces.srv import SetParameters
        from sensor_msgs.msg import FluidPressure
        from std_msgs.msg import String

        from hgb_ros.common import own_context, qos
        self.rclpy = rclpy
        self.ctx = own_context('hgb-piezo-map', ros_args, domain_id)
        self.node = rclpy.create_node('hgb_piezo_map', context=self.ctx)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.samples: list[tuple[float, float]] = []
        self.injection: InjectionState | None = None
        s = itf.ORIFICE_PRESSURE[orifice - 1]
        self.node.create_subscription(FluidPressure, s.name,
                                      lambda m: self.samples.append((time.monotonic(), float(m.fluid_pressure))),
                                      qos(s, True))
        self.node.create_subscription(String, itf.INJECTION_STATE.name, self._state, qos(itf.INJECTION_STATE, True))
        self.params = self.node.create_client(SetParameters, '/injection_node/set_parameters')

    def _state(self, msg) -> None:
        try:
            self.injection = decode(msg.data, InjectionState)
        except StateError:
            pass                                    # not the documented state: as if none came

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(end - time.monotonic(), 0.0)))

    def set_test(self, orifice: int, volts: float) -> tuple[bool, str]:
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters
        req = SetParameters.Request(parameters=[Parameter(name='piezo.test_voltage', value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[float(orifice), float(volts)]))])
        fut = self.params.call_async(req)
        end = time.monotonic() + 5.0
        while not fut.done() and time.monotonic() < end:
            self.spin(0.05)
        if not fut.done():
            return False, 'injection_node did not answer its parameter service'
        r = fut.result().results[0]
        return r.successful, r.reason

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


#: The longest wait past a step's dwell for the transducer's first reading (s): it publishes
#: at 10 Hz, and a busy PC delays it.
READING_WAIT_S = 5.0


def measure(ses: Session, orifice: int, volts: np.ndarray, settle: float, dwell: float, supply_limit: float,
            progress=None) -> tuple[list[tuple[float, float, float]], str | None]:
    """(V, mean p, std p) per step, and why it stopped early (None: every step done)."""
    points = []
    for i, v in enumerate(volts):
        ok, why = ses.set_test(orifice, float(v))
        if not ok:
            return points, f'injection_node refused {v:g} V: {why}'
        ses.spin(settle)
        t0 = time.monotonic()
        ses.spin(dwell)
        end = time.monotonic() + READING_WAIT_S        # a dwell shorter than the readings' period (or late ones)
        while not any(t >= t0 for t, _ in ses.samples) and time.monotonic() < end:
            ses.spin(0.05)
        vals = np.array([p for t, p in ses.samples if t >= t0])
        if ses.injection is not None and ses.injection.held_by:
            return points, f'the injection is held by {ses.injection.held_by}: stopped at {v:g} V'
        if vals.size == 0:
            return points, f'no /hgb/pressure/orifice_{orifice} reading at {v:g} V (is its transducer wired?)'
        points.append((float(v), float(vals.mean()), float(vals.std())))
        if progress:
            progress(i + 1, len(volts), v, vals.mean())
        if vals.mean() > supply_limit:
            return points, f'{vals.mean():.0f} Pa at {v:g} V passes the supply limit {supply_limit:.0f} Pa: stopped'
    return points, None


def main(argv=None) -> int:
    own, ros = split_ros_args(argv)
    return guarded('hgb-piezo-map', lambda: _main(own, ros))


def _main(argv, ros) -> int:
    ap = Parser(prog='hgb-piezo-map', description=__doc__.split('\n\n')[0], epilog=ROS_ARGS_HELP,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--orifice', type=int, required=True, choices=(1, 2, 3, 4))
    ap.add_argument('--voltages', type=voltages_arg, default=voltages_arg('0:120:10'), metavar='LO:HI:STEP',
                    help='piezo volts (default 0:120:10)')
    ap.add_argument('--settle', type=finite_type('--settle', 0.0, 600.0), default=1.0, help='s at each step first')
    ap.add_argument('--dwell', type=finite_type('--dwell', 0.05, 600.0), default=2.0, help='s averaged per step')
    ap.add_argument('--supply-limit', type=finite_type('--supply-limit', 101325.0, 1.2e6), default=851325.0,
                    metavar='PA', help='stop above this orifice pressure (Pa absolute, default 851325)')
    ap.add_argument('--write', metavar='FILE', help='put the table into this parameter file\'s injection_node')
    ap.add_argument('--domain-id', type=int, default=None)
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args(argv)
    if a.write and not Path(a.write).is_file():
        raise UsageError(f'--write {a.write}: no such parameter file')
    ses = Session(a.orifice, a.domain_id, ros)
    try:
        end = time.monotonic() + 20.0                  # a node just started may still be configuring
        while (ses.injection is None or ses.injection.lifecycle != 'active' or not ses.samples) and \
                time.monotonic() < end:
            ses.spin(0.1)                               # ... and the transducer's first reading
        if ses.injection is None:
            raise UsageError(f'no injection_node state on {itf.INJECTION_STATE.name}: is the node running in this '
                             'domain?')
        if not ses.samples:
            raise UsageError(f'no /hgb/pressure/orifice_{a.orifice} reading: is its transducer wired '
                             '(sensor_node\'s daqmx.pressure_channels)?')
        if ses.injection.lifecycle != 'active':
            raise UsageError(f'injection_node is {ses.injection.lifecycle}, not active: activate it first')
        if ses.injection.held_by:
            raise UsageError(f'the injection is held by {ses.injection.held_by}: reset the supervisor first')
        say = None if a.json else (lambda i, n, v, p: print(f'  step {i}/{n}: {v:6.1f} V -> {p:9.0f} Pa', flush=True))
        try:
            points, stopped = measure(ses, a.orifice, a.voltages, a.settle, a.dwell, a.supply_limit, say)
        finally:
            ses.set_test(0, 0.0)
    finally:
        ses.close()
    if not points:
        raise UsageError(stopped or 'no point measured')
    fit = fit_map([p[0] for p in points], [p[1] for p in points])
    out = {'orifice': a.orifice, 'stopped': stopped, 'fit': fit,
           'noise_pa': [p[2] for p in points], 'written': None}
    if a.write:
        write_tables(Path(a.write), fit['table_pressure'], fit['table_voltage'])
        out['written'] = a.write
    if a.json:
        out['inputs'] = provenance('hgb-piezo-map', 'hgb_injection', orifice=a.orifice,
                                   voltages=[float(v) for v in a.voltages], settle_s=a.settle, dwell_s=a.dwell,
                                   supply_limit_pa=a.supply_limit, write=a.write)
        print(json_text(out, indent=2))
    else:
        print(f'orifice {a.orifice}: {len(points)} points' + (f' ({stopped})' if stopped else '') +
              f'; cubic fit residuals rms {fit["residual_rms_pa"]:.0f} Pa, max {fit["residual_max_pa"]:.0f} Pa')
        print('  piezo.table_pressure: ' + json.dumps(fit['table_pressure']))
        print('  piezo.table_voltage:  ' + json.dumps(fit['table_voltage']))
        if a.write:
            print(f'  written to {a.write} (restart injection_node to use it)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
