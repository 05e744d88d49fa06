"""hgb-campaign: a test campaign on the graph, from plan to report.

    hgb-campaign run PLAN.yaml --out DIR [--attach] [--params FILE] [--json]
    hgb-campaign analyse DIR [--json]
    hgb-campaign export DIR --format mat|csv [--out DIR] [--json]   # one file per step (export.py)

``run`` starts the graph (as hgb-graph does; default parameters: the digital
twin, ``share/hgb_bringup/config/twin.yaml``) or, with ``--attach``, drives a running one
(the rig, in the current ROS domain), and records everything into one bag
(DIR/bag, ``recorder_node``).  For each step of the plan it commands the
injection, sets the speed (the simulated rig's ``sim.speed_rpm``; on the rig it
tells the operator what to set and waits for the measured speed), waits until
the setpoints and the speed have settled, then ``settle_s`` more, and dwells
``dwell_s`` (a ramp, up or down: for as long as it takes), marking each event on
``/hgb/campaign/step``.  Ctrl-C commands ``none`` (actuators safe), closes the bag
and reports the steps completed.  ``analyse`` redoes the analysis from the bag
alone; both write DIR/report/ (steps.csv, thresholds.csv, report.md, PNGs).

A plan (YAML)::

    steps:
      - {label: b@4000, speed_rpm: 4000, strategy: b, settle_s: 2, dwell_s: 20}
      - {label: runup a, ramp: {from: 10000, to: 13500, rpm_per_s: 100}, strategy: a, settle_s: 2}
      - {label: coast-down b, ramp: {from: 9000, to: 3000, rpm_per_s: 100}, strategy: b}
      - {label: custom, speed_rpm: 5000, pressures: [101325, 500000, 101325, 300000], dwell_s: 30,
         impacts: 2.0}
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hgb_core.cli_common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    ROS_ARGS_HELP,
    Parser,
    UsageError,
    add_measured_mode,
    guarded,
    json_text,
    split_ros_args,
    stop_signals,
)
from hgb_core.inputs import load_yaml, quote
from hgb_core.provenance import path_record, provenance

from . import export, paths
from .campaign_driver import Driver
from .campaign_report import analyse
from .errors import CampaignError

MAX_STEPS = 500


@dataclass
class Step:
    label: str
    speed_rpm: float | None = None
    ramp: dict | None = None
    strategy: str | None = None
    pressures: list | None = None
    settle_s: float = 2.0
    dwell_s: float = 20.0
    impacts: float = 0.0

    @property
    def start_rpm(self) -> float:
        return float(self.ramp['from']) if self.ramp else float(self.speed_rpm)

    @property
    def spec(self) -> str:
        if self.pressures is not None:
            return 'custom@' + ','.join(f'{float(p):.1f}' for p in self.pressures)
        return self.strategy or 'none'

    def to_dict(self) -> dict:
        d = {'label': self.label, 'strategy': self.spec, 'settle_s': self.settle_s, 'dwell_s': self.dwell_s,
             'impacts': self.impacts}
        if self.ramp:
            d['ramp'] = {k: float(self.ramp[k]) for k in ('from', 'to', 'rpm_per_s')}
        else:
            d['speed_rpm'] = float(self.speed_rpm)
        return d


#: The limits a plan is held to: those the nodes enforce (sensor_node's speed and
#: twin ramp-rate ranges, the supply pressure) and stated bounds on the times.
LIMITS = {'speed_rpm': (0.0, 40000.0), 'rpm_per_s': (1.0, 1e4), 'settle_s': (0.0, 600.0),
          'dwell_s': (0.0, 3600.0), 'ramp_s': (0.5, 3600.0), 'impacts': (0.5, 3600.0)}
FIELDS = {'label', 'speed_rpm', 'ramp', 'strategy', 'pressures', 'settle_s', 'dwell_s', 'impacts'}


def _number(value, what: str, where: str) -> float:
    """A finite number of a plan (a YAML boolean is not one), within LIMITS[what] if listed."""
    if isinstance(value, str):              # YAML 1.1 reads 1e9 (no dot, no sign) as a text
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CampaignError(f'{where}: {what} must be a number, got {quote(value)}')
    v = float(value)
    lo, hi = LIMITS.get(what, (-np.inf, np.inf))
    if not np.isfinite(v):
        raise CampaignError(f'{where}: {what} is not a finite number')
    if not lo <= v <= hi:
        raise CampaignError(f'{where}: {what} {v:g} is outside {lo:g}..{hi:g}')
    return v


def supply_of(params) -> float:
    """The supply pressure (Pa abs) a plan's pressures may reach: the graph parameters'
    ``supply_pressure`` of injection_node (else ``sim.supply_pressure``, else the default)."""
    from hgb_core.strategy import AMBIENT_PA
    default = 851325.0
    if params is None:
        return default
    data = load_yaml(params, CampaignError)
    if not isinstance(data, dict):
        raise CampaignError(f'{params}: graph parameters are a mapping of node names')
    for node, key in (('injection_node', 'supply_pressure'), ('sensor_node', 'sim.supply_pressure')):
        section = data.get(node)
        values = section.get('ros__parameters') if isinstance(section, dict) else None
        if isinstance(values, dict) and key in values:
            return _number(values[key], key, str(params)) if values[key] is not None else default
    return max(default, AMBIENT_PA)


def load_plan(path, supply_pa: float = 851325.0) -> list[Step]:
    """The steps of a plan, each checked against :data:`LIMITS` and the supply pressure;
    a CampaignError names the first problem."""
    data = load_yaml(path, CampaignError)
    steps = data.get('steps') if isinstance(data, dict) else None
    if not isinstance(steps, list) or not steps:
        raise CampaignError(f'{path}: needs a non-empty list "steps"')
    if len(steps) > MAX_STEPS:
        raise CampaignError(f'{path}: {len(steps)} steps, more than the limit of {MAX_STEPS}')
    from hgb_core.strategy import AMBIENT_PA, StrategyError, resolve
    out = []
    for k, s in enumerate(steps, start=1):
        where = f'{path}: step {k}'
        if not isinstance(s, dict):
            raise CampaignError(f'{where}: a step is a mapping')
        unknown = set(s) - FIELDS
        if unknown:
            raise CampaignError(f'{where}: unknown field(s) {quote(sorted(map(str, unknown)))}')
        if ('speed_rpm' in s) == ('ramp' in s):
            raise CampaignError(f'{where}: give either speed_rpm or ramp')
        if 'strategy' in s and 'pressures' in s:
            raise CampaignError(f'{where}: give either strategy or pressures')
        label = s.get('label', f'step {k}')
        if not isinstance(label, (str, int, float)) or isinstance(label, bool) or len(str(label)) > 200:
            raise CampaignError(f'{where}: label must be a short text, got {quote(label)}')
        pressures = s.get('pressures')
        if pressures is not None and not (isinstance(pressures, list) and len(pressures) <= 16):
            raise CampaignError(f'{where}: pressures must be a list of numbers, got {quote(pressures)}')
        strategy = s.get('strategy')
        if strategy is not None and not isinstance(strategy, str):
            raise CampaignError(f'{where}: strategy must be a text, got {quote(strategy)}')
        st = Step(label=str(label), strategy=strategy,
                  pressures=None if pressures is None else [_number(v, 'pressure', where) for v in pressures],
                  settle_s=_number(s.get('settle_s', 2.0), 'settle_s', where),
                  dwell_s=_number(s.get('dwell_s', 20.0), 'dwell_s', where),
                  impacts=0.0 if s.get('impacts', 0.0) == 0 and not isinstance(s.get('impacts'), bool)
                  else _number(s.get('impacts'), 'impacts', where))
        if 'ramp' in s:
            r = s['ramp']
            if not isinstance(r, dict) or set(r) != {'from', 'to', 'rpm_per_s'}:
                raise CampaignError(f'{where}: ramp needs from, to, rpm_per_s')
            st.ramp = {'from': _number(r['from'], 'speed_rpm', where), 'to': _number(r['to'], 'speed_rpm', where),
                       'rpm_per_s': _number(r['rpm_per_s'], 'rpm_per_s', where)}
            if st.ramp['to'] == st.ramp['from']:
                raise CampaignError(f'{where}: a ramp runs up (from < to) or coasts down (from > to), not from '
                                    f'{st.ramp["from"]:g} to the same speed (a dwell: speed_rpm)')
            _number(abs(st.ramp['to'] - st.ramp['from']) / st.ramp['rpm_per_s'], 'ramp_s', where + ' (ramp duration)')
        else:
            st.speed_rpm = _number(s['speed_rpm'], 'speed_rpm', where)
        try:
            resolve(st.spec, AMBIENT_PA, supply_pa)
        except StrategyError as exc:
            raise CampaignError(f'{where}: {exc}') from None
        out.append(st)
    return out


#: The abort reason of a campaign stopped by Ctrl-C (exit code 130).
INTERRUPTED = 'interrupted (Ctrl-C, SIGTERM or SIGHUP)'


def run_campaign(plan_path, out, attach: bool = False, params=None, progress=True, ros_args=(),  # noqa: C901 - one pass over a file or a run whose branches are its cases, tested case by case
                 measured_mode: str = 'nearest') -> dict:
    """Run a plan on the graph, record it, analyse the bag (its Tables 3-4 by ``measured_mode``)."""
    import os
    import signal

    from hgb_core.strategy import AMBIENT_PA, resolve

    from .graph import read_nodes, ros_env, start_node, stop_node, stop_nodes
    install = paths.install_tree()
    params = params or str(paths.config('twin.yaml'))
    if not Path(params).exists():
        raise UsageError(f'--params {params} does not exist')
    steps = load_plan(plan_path, supply_of(params))        # the plan and the parameters checked first
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise UsageError(f'--out {out} exists and is not empty')
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda m: print(m, file=sys.stderr, flush=True)) if progress else (lambda m: None)
    from hgb_core.domains import claim as claim_domain
    domain = int(os.environ.get('ROS_DOMAIN_ID', '0')) if attach else claim_domain().domain
    env = ros_env(install, domain)
    procs = {}
    if not attach:
        for package, exe, _ in read_nodes(paths.launch_file()):
            procs[exe] = start_node(install, package, exe, env, [params])
    recorder = start_node(install, 'hgb_sensors', 'recorder_node', env, [],
                          extra_args=['-p', f'out:={out / "bag"}'])
    drv = Driver(domain, ros_args=ros_args)
    done, aborted = 0, None
    # Ctrl-C, SIGTERM and SIGHUP stop the campaign between callbacks (Driver.spin raises it)
    old = {sig: signal.signal(sig, lambda *_: setattr(drv, 'interrupted', True)) for sig in stop_signals()}
    t0 = time.monotonic()
    try:
        drv.wait(lambda: drv.speed_rpm is not None and drv.mon.setpoint is not None, 30,
                 'the graph (speed on the joint state, injection setpoints)')
        drv.wait(lambda: drv.pub_step.get_subscription_count() > 0, 10, 'the recorder')
        for k, st in enumerate(steps, start=1):
            pressures = resolve(st.spec, AMBIENT_PA).pressures
            say(f'[{time.monotonic() - t0:6.1f} s] step {k}/{len(steps)} {st.label}: {st.spec} at '
                f'{st.start_rpm:.0f} rpm' + (f', ramp to {st.ramp["to"]:.0f} rpm' if st.ramp else ''))
            drv.mark(k, st, 'settling')
            drv.command(st.spec, pressures)
            sim = drv.set_sim(**{'twin.ramp_rpm_per_s': 0.0, 'sim.speed_rpm': st.start_rpm,
                                 'sim.impact_period': 0.0})
            if not sim:
                say(f'  set the rotor speed to {st.start_rpm:.0f} rpm (waiting for the measured speed)')
            tol = max(0.01 * st.start_rpm, 20.0)
            drv.wait(lambda: drv.speed_rpm is not None and abs(drv.speed_rpm - st.start_rpm) < tol, 600,  # noqa: B023 - called at once, in the loop
                     f'the speed {st.start_rpm:.0f} rpm')
            drv.spin(st.settle_s)
            drv.wait(drv.sensor_up_to_date, 60, 'the simulated rig\'s modes for this operating point')
            dwell = st.dwell_s
            if st.ramp and drv.set_sim(**{'twin.prefetch_to_rpm': st.ramp['to']}):
                # the twin computes the run-up's modal points first, as the rig has them at once
                drv.wait(lambda: drv.prefetched(st.ramp['to']), 180, 'the simulated rig\'s modes along the run-up')  # noqa: B023 - called at once, in the loop
            if st.ramp:
                dwell = abs(st.ramp['to'] - st.ramp['from']) / st.ramp['rpm_per_s']
                if not drv.set_sim(**{'twin.ramp_rpm_per_s': st.ramp['rpm_per_s'], 'sim.speed_rpm': st.ramp['to']}):
                    say(f'  ramp the rotor to {st.ramp["to"]:.0f} rpm at {st.ramp["rpm_per_s"]:.0f} rpm/s')
            if st.impacts > 0:
                drv.set_sim(**{'sim.impact_period': st.impacts})
            drv.mark(k, st, 'dwell', dwell_s=dwell)
            drv.spin(dwell)
            drv.mark(k, st, 'done')
            if st.impacts > 0:
                drv.set_sim(**{'sim.impact_period': 0.0})
            done = k
    except KeyboardInterrupt:
        aborted = INTERRUPTED
    except CampaignError as exc:
        aborted = str(exc)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        try:
            if done < len(steps):
                drv.mark(done + 1, steps[min(done, len(steps) - 1)], 'aborted', reason=aborted or '',
                         planned=[st.label for st in steps])
            drv.mon.send_command('none')               # actuators safe
            drv.spin(0.5)
        finally:
            drv.close()
            stop_nodes(procs)                           # all at once; the recorder after them, its bag whole
            stop_node(recorder, timeout=10.0)
    say(f'[{time.monotonic() - t0:6.1f} s] {done} of {len(steps)} steps done' + (f'; {aborted}' if aborted else '')
        + '; analysing the bag')
    result = analyse(out, progress=progress, measured_mode=measured_mode)
    result['aborted'] = aborted
    result['interrupted'] = aborted == INTERRUPTED
    return result


def main(argv=None) -> int:
    own, ros = split_ros_args(argv)

    def go() -> int:
        ap = Parser(prog='hgb-campaign', description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
                    epilog=ROS_ARGS_HELP + ' (run: the runner\'s own participant; with --attach, e.g. --enclave '
                                           '/hgb/campaign)')
        sub = ap.add_subparsers(dest='command', parser_class=Parser)
        r = sub.add_parser('run', help='run a plan on the graph and report')
        r.add_argument('plan', metavar='PLAN.yaml')
        r.add_argument('--out', required=True, metavar='DIR')
        r.add_argument('--attach', action='store_true', help='drive the running graph (the rig) in this ROS domain')
        r.add_argument('--params', metavar='FILE', help='graph parameters (default share/hgb_bringup/config/twin.yaml)')
        r.add_argument('--json', action='store_true')
        add_measured_mode(r)
        a_ = sub.add_parser('analyse', help='the report again, from the campaign bag alone')
        a_.add_argument('dir', metavar='DIR')
        a_.add_argument('--json', action='store_true')
        add_measured_mode(a_)
        export.add_parser(sub)
        a = ap.parse_args(own)
        if a.command in (None, 'export'):
            return export.command(a) if a.command else (ap.print_help() or 2)
        t = time.perf_counter()
        if a.command == 'run':
            res = run_campaign(a.plan, a.out, a.attach, a.params, not a.json, ros, a.measured_mode)
        else:
            res = analyse(a.dir, progress=not a.json, measured_mode=a.measured_mode)
        res['seconds'] = time.perf_counter() - t
        if a.json:
            res['inputs'] = provenance('hgb-campaign', 'hgb_bringup', command=a.command, measured_mode=a.measured_mode, **(
                {'plan': path_record(a.plan), 'params': path_record(a.params or paths.config('twin.yaml')),
                 'attach': a.attach} if a.command == 'run' else {'bag': path_record(Path(a.dir) / 'bag')}))
            print(json_text(res, indent=2, default=float))
        else:
            print(f'report: {res["report"]} ({len(res["steps"])} rows, {len(res["thresholds"])} thresholds, '
                  f'{res["seconds"]:.1f} s)')
            for f in res.get('failures', []):
                print(f'  step {f["step"]} {f["label"]}: {f["reason"]}')
        if res.get('aborted'):                     # the report of the steps done is written either way
            return EXIT_INTERRUPTED if res.get('interrupted') else EXIT_FAILED
        return EXIT_OK
    return guarded('hgb-campaign', go)


if __name__ == '__main__':
    raise SystemExit(main())
