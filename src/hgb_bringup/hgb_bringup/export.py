"""``hgb-campaign export DIR --format mat|csv``: one file per campaign step, for the
lab's own scripts (MATLAB, spreadsheets): the step's dwell, sample by sample.

A step's samples are those the campaign report analyses (``campaign_report.step_blocks``:
the probe blocks stamped from its dwell's event to the next), so the counts agree.
Columns (SI units, pressures Pa absolute): ``t`` (s from the step's first sample, by the
sample count: uniform at 1/fs, a gap in the record a jump), ``x``, ``y`` (m), ``angle``
(rad, NaN without an encoder), ``speed_rpm``, ``setpoint_1..4`` and ``pressure_1..4``
(the last value published at or before each sample: NaN before the first, and for a
transducer not wired).  The step's metadata (its number, label, strategy, speed or ramp
(a struct ``from``, ``to``, ``rpm_per_s`` in MAT, JSON in CSV), ``t0_epoch`` (the first
sample's time, s since the epoch), dwell start and end, the bag, ``impacts_s`` (the
impacts the identification found, s from the first sample)) is the file's header (CSV:
``# key: value`` lines) or the ``meta`` struct (MAT, ``scipy.io.savemat``).  The modes
the campaign report identified in the step (its steps.csv: mode, speed_rpm,
frequency_hz, frequency_std_hz, damping_factor, damping_std, whirl and the model's
frequency and damping factor) are the ``modes`` struct (MAT) or ``step_NN_modes.csv``;
the report is made first when it is missing or older than the bag.

The step's 1X and 2X vectors against speed (order tracking on the encoder angle over the
step's longest gap-free part, 16-revolution windows: :mod:`hgb_bringup.campaign_orders`,
the columns of ``hgb-runup``'s runup_vectors.csv: ``time_s`` (s from the part's first
sample), ``speed_rpm``, ``mean_x_m``, ``mean_y_m``, ``{1,2}X_{x,y}_amplitude_m`` (m pk),
``_lag_deg`` (degrees of lag from the keyphasor), ``_sigma_m`` (m)) are the ``orders``
struct (MAT, whose field names begin with a letter: ``order1X_x_amplitude_m``...) or
``step_NN_orders.csv``; a step without an encoder angle has none, and
its metadata's ``orders`` says why.

Damage is reported, never hidden: the bag's (``hgb_core.bags``: cut, unreadable chunks)
in ``bag_damage``, and per step in its ``damage`` (JSON, and the metadata's ``damage``):
a dwell the bag ends inside ("the dwell cut short: 6.0 of its 20.0 s"), samples lost in
gaps of the block sequence.  ``--strict`` refuses a damaged bag (exit 2) before writing.
"""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

from hgb_core import interfaces as itf
from hgb_core.cli_common import UsageError, json_text
from hgb_core.provenance import path_record, provenance
from hgb_identification.steps import step_event, windows

from . import campaign_orders
from .campaign_report import longest_record, step_blocks
from .errors import CampaignError

FORMATS = ('mat', 'csv')


def add_parser(sub) -> None:
    e = sub.add_parser('export', help='one file per step (probes, speed, setpoints, pressures, metadata)')
    e.add_argument('dir', metavar='DIR', help='a campaign directory (its bag/)')
    e.add_argument('--format', choices=FORMATS, default='mat')
    e.add_argument('--out', metavar='DIR', help='where the files go (default DIR/export)')
    e.add_argument('--strict', action='store_true', help='refuse a damaged bag (cut, lost samples) instead of '
                   'exporting what it holds with the damage reported')
    e.add_argument('--json', action='store_true')


def command(a) -> int:
    res = export(a.dir, a.format, a.out, a.strict, progress=not a.json)
    if a.json:
        res['inputs'] = provenance('hgb-campaign', 'hgb_bringup', command='export', format=a.format,
                                   bag=path_record(Path(a.dir) / 'bag'))
        print(json_text(res, indent=2))
    else:
        if not res['bag_damage']['intact']:
            print(f'hgb-campaign: WARN: the bag is damaged: {res["bag_damage_summary"]}', file=sys.stderr)
        for f in res['files']:
            print(f'step {f["step"]}: {f["path"]} ({f["samples"]} samples, {f["seconds"]:.1f} s; '
                  f'{f["order_windows"]} order windows)')
            for d in f['damage']:
                print(f'hgb-campaign: WARN: step {f["step"]}: {d}', file=sys.stderr)
    return 0


def _read(bag: Path):
    from hgb_core.bags import BagError, BagReader
    from hgb_core.probe_codec import CodecError, decode_probe
    topics = [itf.CAMPAIGN_STEP.name, itf.PROBE.name, itf.JOINT_STATE.name, itf.INJECTION_SETPOINT.name,
              *(s.name for s in itf.ORIFICE_PRESSURE)]
    events, blocks, speed, setp, press = [], [], [], [], {k: [] for k in range(itf.N_ORIFICES)}
    try:
        reader = BagReader(bag)
        for m in reader.messages(topics):
            t = m.log_time_ns * 1e-9
            if m.topic == itf.CAMPAIGN_STEP.name:
                e = step_event(m.msg)                  # as the analysis reads it; malformed: no step to export
                if 'malformed' not in e:
                    events.append((m.log_time_ns, e))
            elif m.topic == itf.PROBE.name:
                try:
                    blocks.append((m.log_time_ns, decode_probe(m.msg)))
                except CodecError:
                    continue
            elif m.topic == itf.JOINT_STATE.name:
                if (v := itf.rotor_speed_rpm(m.msg)) is not None:
                    speed.append((t, v))
            elif m.topic == itf.INJECTION_SETPOINT.name:
                if len(m.msg.data) == itf.N_ORIFICES:
                    setp.append((t, *np.asarray(m.msg.data, float)))
            else:
                press[int(m.topic.rsplit('_', 1)[1]) - 1].append((t, float(m.msg.fluid_pressure)))
    except BagError as exc:
        raise CampaignError(str(exc)) from None
    return events, blocks, speed, setp, press, reader.damage


def step_damage(e: dict, end, sel: list) -> list[str]:
    """What a step's record lacks: a dwell the bag ends inside (``end`` None: no event
    after it), samples lost in gaps of its blocks' sample numbers."""
    out = []
    have = sum(b.n for b in sel) / sel[0].fs
    want = e.get('dwell_s')
    if end is None and isinstance(want, (int, float)) and not isinstance(want, bool):
        if have < 0.98 * want:
            out.append(f'the dwell cut short: {have:.1f} of its {float(want):.1f} s (the bag ends inside it)')
    elif end is None:
        out.append(f'the dwell cut short: the bag ends inside it ({have:.1f} s held; no event after it)')
    gaps = [b.first_index - a.next_index for a, b in zip(sel, sel[1:]) if b.first_index > a.next_index]
    if gaps:
        out.append(f'{sum(gaps)} samples lost in {len(gaps)} gap(s) of the record')
    return out


def _held(times: np.ndarray, series, width: int) -> np.ndarray:
    """The last value of ``series`` ((t, v...) rows) at or before each time (NaN before the first)."""
    out = np.full((times.size, width), np.nan)
    if not series:
        return out
    s = np.array(sorted(series))
    k = np.searchsorted(s[:, 0], times, side='right') - 1
    ok = k >= 0
    out[ok] = s[k[ok], 1:]
    return out


def export(directory, fmt: str = 'mat', out=None, strict: bool = False, progress: bool = False) -> dict:
    """Write one file per step of the campaign in ``directory``; returns what was written
    (and the damage: the bag's, each step's); ``strict``: refuse a damaged bag."""
    if fmt not in FORMATS:
        raise UsageError(f'--format must be one of {", ".join(FORMATS)}, got {fmt!r}')
    directory = Path(directory)
    bag = directory / 'bag'
    if not bag.exists():
        raise CampaignError(f'{bag}: no campaign bag (hgb-campaign run writes DIR/bag)')
    events, blocks, speed, setp, press, damage = _read(bag)
    if not events:
        raise CampaignError(f'{bag}: no campaign step events: not a campaign bag (hgb-identify --window T0:T1 '
                            'selects a part of a plain record)')
    steps = []
    for step, (e, start, end) in sorted(windows(events).items()):
        lo, hi = start * 1e-9, np.inf if end is None else end * 1e-9
        sel = step_blocks(blocks, start, end)              # the report's selection: its samples are these
        if sel:
            steps.append((step, e, lo, hi, sel, step_damage(e, end, sel)))
    if strict and (not damage.intact or any(d for *_, d in steps)):
        raise CampaignError(f'{bag}: damaged (--strict): ' + '; '.join(
            ([] if damage.intact else [damage.summary()]) + [f'step {s}: {", ".join(d)}' for s, *_, d in steps if d]))
    out = Path(out) if out else directory / 'export'
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f'--out {out}: {exc.strerror or exc}') from None
    identified = _identified(directory, progress)
    files = []
    for step, e, lo, hi, sel, hurt in steps:
        # time from the step's first sample by the sample count (the acquisition's clock: uniform, a gap a jump)
        t = np.concatenate([(b.first_index - sel[0].first_index + np.arange(b.n)) / b.fs for b in sel])
        t_epoch = sel[0].stamp_ns * 1e-9 + t
        cols = {'t': t, 'x': np.concatenate([b.x for b in sel]), 'y': np.concatenate([b.y for b in sel]),
                'angle': np.concatenate([b.angle if b.angle is not None else np.full(b.n, np.nan) for b in sel]),
                'speed_rpm': _held(t_epoch, speed, 1)[:, 0]}
        sp = _held(t_epoch, setp, itf.N_ORIFICES)
        for k in range(itf.N_ORIFICES):
            cols[f'setpoint_{k + 1}'] = sp[:, k]
        for k in range(itf.N_ORIFICES):
            cols[f'pressure_{k + 1}'] = _held(t_epoch, press[k], 1)[:, 0]
        modes, impacts = identified.get(step, ({}, []))
        meta = {'step': step, 'label': str(e.get('label', '')), 'strategy': str(e.get('strategy', '')),
                'speed_rpm': e.get('speed_rpm', float('nan')), 'ramp': e.get('ramp') or '',
                't0_epoch': sel[0].stamp_ns * 1e-9, 'dwell_start_s': lo,
                'dwell_end_s': float(hi) if np.isfinite(hi) else float(t_epoch[-1]),
                'sample_rate_hz': sel[0].fs, 'bag': str(bag), 'damage': '; '.join(hurt) or 'none',
                'impacts_s': impacts, 'modes': f'{len(modes.get("mode", []))} identified (the campaign report\'s)',
                'units': 't s from the step\'s first sample (t0_epoch: its time, s since the epoch), x y m, angle '
                         'rad, speed rpm, pressures Pa absolute, impacts s from the first sample'}
        x, y, angle, _, fs, _ = longest_record(sel)
        tr, why = campaign_orders.step_track(x, y, angle, fs)
        orders = {} if tr is None else tr.columns()
        meta['orders'] = why or f'orders {",".join(map(str, tr.orders))} in {tr.speed_rpm.size} windows'
        path = out / f'step_{step:02d}.{fmt}'
        entry = {'step': step, 'path': str(path), 'samples': int(t.size), 'seconds': float(t[-1] - t[0]),
                 'order_windows': 0 if tr is None else int(tr.speed_rpm.size), 'damage': hurt,
                 'modes': len(modes.get('mode', [])), 'impacts': len(impacts)}
        try:
            _write(path, fmt, cols, meta, {'orders': orders, 'modes': modes}, entry, out, step)
        except OSError as exc:
            raise UsageError(f'cannot write {path}: {exc.strerror or exc}') from None
        files.append(entry)
    return {'dir': str(out), 'format': fmt, 'files': files, 'bag_damage': damage.to_dict(),
            'bag_damage_summary': damage.summary()}


def _write(path: Path, fmt: str, cols: dict, meta: dict, tables: dict, entry: dict, out: Path, step: int) -> None:
    """One step's file (and, as CSV, its orders' and modes' files, named in ``entry``);
    ``tables``: {'orders': columns, 'modes': columns}, either empty."""
    orders, modes = tables['orders'], tables['modes']
    if fmt == 'mat':
        from scipy.io import savemat
        meta = {**meta, 'impacts_s': np.asarray(meta['impacts_s'], float)}
        savemat(path, {**cols, 'meta': {k: ('' if v is None else v) for k, v in meta.items()},
                       **({'orders': {('order' + k if k[0].isdigit() else k): v for k, v in orders.items()}}
                          if orders else {}),
                       **({'modes': modes} if modes else {})}, do_compression=True, oned_as='column')
    else:
        meta = {**meta, 'ramp': json.dumps(meta['ramp']) if meta['ramp'] else '',
                'impacts_s': ' '.join(f'{v:.4f}' for v in meta['impacts_s'])}
        write_csv(path, meta, cols, '%.17g')
        if orders:
            entry['orders_path'] = str(write_csv(out / f'step_{step:02d}_orders.csv', meta, orders, '%.9g'))
        if modes:
            entry['modes_path'] = str(write_csv(out / f'step_{step:02d}_modes.csv', meta, modes, '%.9g'))


#: A mode's whirl as a number, as the graph's tables give it (docs/interfaces.md).
WHIRL = {'forward': 1.0, 'backward': -1.0}
#: The campaign report's columns of an identified mode that the export carries (whirl +1 / -1).
MODE_COLUMNS = ('mode', 'speed_rpm', 'frequency_hz', 'frequency_std_hz', 'damping_factor', 'damping_std', 'whirl',
                'model_frequency_hz', 'model_damping_factor')


def _identified(directory: Path, progress: bool) -> dict:
    """Each step's identified modes ({column: values}) and impact times (s from its first
    sample), from the campaign report's steps.csv; the report is made again first when it
    is missing or older than the bag (``hgb-campaign analyse``'s analysis)."""
    from .campaign_report import analyse
    steps_csv, meta = directory / 'report' / 'steps.csv', directory / 'bag' / 'metadata.yaml'
    if not steps_csv.exists() or (meta.exists() and steps_csv.stat().st_mtime < meta.stat().st_mtime):
        if progress:
            print(f'hgb-campaign: {steps_csv} missing or older than the bag: analysing the campaign first ...',
                  file=sys.stderr, flush=True)
        analyse(directory, progress)
    with open(steps_csv) as f:
        rows = [r for r in csv.DictReader(f) if r['mode'] not in ('', 'failed')]
    out: dict = {}
    for r in rows:
        modes, impacts = out.setdefault(int(r['step']), ({c: [] for c in MODE_COLUMNS}, []))
        for c in MODE_COLUMNS:
            v = r[c]
            modes[c].append(WHIRL[v] if c == 'whirl' and v in WHIRL else float(v) if v not in ('', None)
                            else float('nan'))
        if not impacts and r.get('impact_times_s'):
            impacts.extend(float(v) for v in r['impact_times_s'].split())
    return out


def write_csv(path: Path, meta: dict, cols: dict, fmt: str) -> Path:
    """A table of named columns, ``meta`` as ``# key: value`` lines above it."""
    with open(path, 'w', newline='') as f:
        for k, v in meta.items():
            f.write(f'# {k}: {v}\n')
        w = csv.writer(f)
        w.writerow(list(cols))
        w.writerows(zip(*(np.char.mod(fmt, c) for c in cols.values())))
    return path
