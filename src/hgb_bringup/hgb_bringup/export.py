"""``hgb-campaign export DIR --format mat|csv``: one file per campaign step, for the
lab's own scripts (MATLAB, spreadsheets): the step's dwell, sample by sample.

Columns (SI units, pressures Pa absolute): ``t`` (s since the epoch), ``x``, ``y`` (m),
``angle`` (rad, NaN without an encoder), ``speed_rpm``, ``setpoint_1..4`` and
``pressure_1..4`` (the last value published at or before each sample: NaN before the
first, and for a transducer not wired).  The step's metadata (its number, label,
strategy, speed or ramp, dwell start and end, the bag) is the file's header (CSV:
``# key: value`` lines) or the ``meta`` struct (MAT, ``scipy.io.savemat``).
"""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from hgb_core import interfaces as itf
from hgb_core.cli_common import UsageError
from hgb_core.provenance import path_record, provenance
from hgb_identification.steps import step_event, windows

from .errors import CampaignError

FORMATS = ('mat', 'csv')


def add_parser(sub) -> None:
    e = sub.add_parser('export', help='one file per step (probes, speed, setpoints, pressures, metadata)')
    e.add_argument('dir', metavar='DIR', help='a campaign directory (its bag/)')
    e.add_argument('--format', choices=FORMATS, default='mat')
    e.add_argument('--out', metavar='DIR', help='where the files go (default DIR/export)')
    e.add_argument('--json', action='store_true')


def command(a) -> int:
    res = export(a.dir, a.format, a.out)
    if a.json:
        res['inputs'] = provenance('hgb-campaign', 'hgb_bringup', command='export', format=a.format,
                                   bag=path_record(Path(a.dir) / 'bag'))
        print(json.dumps(res, indent=2))
    else:
        for f in res['files']:
            print(f'step {f["step"]}: {f["path"]} ({f["samples"]} samples, {f["seconds"]:.1f} s)')
    return 0


def _read(bag: Path):
    from hgb_core.probe_codec import CodecError, decode_probe
    from hgb_core.bags import BagError, BagReader
    topics = [itf.CAMPAIGN_STEP.name, itf.PROBE.name, itf.JOINT_STATE.name, itf.INJECTION_SETPOINT.name,
              *(s.name for s in itf.ORIFICE_PRESSURE)]
    events, blocks, speed, setp, press = [], [], [], [], {k: [] for k in range(itf.N_ORIFICES)}
    try:
        for m in BagReader(bag).messages(topics):
            t = m.log_time_ns * 1e-9
            if m.topic == itf.CAMPAIGN_STEP.name:
                e = step_event(m.msg)                  # as the analysis reads it; malformed: no step to export
                if 'malformed' not in e:
                    events.append((m.log_time_ns, e))
            elif m.topic == itf.PROBE.name:
                try:
                    blocks.append(decode_probe(m.msg))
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
    return events, blocks, speed, setp, press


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


def export(directory, fmt: str = 'mat', out=None) -> dict:
    """Write one file per step of the campaign in ``directory``; returns what was written."""
    if fmt not in FORMATS:
        raise UsageError(f'--format must be one of {", ".join(FORMATS)}, got {fmt!r}')
    directory = Path(directory)
    bag = directory / 'bag'
    if not bag.exists():
        raise CampaignError(f'{bag}: no campaign bag (hgb-campaign run writes DIR/bag)')
    events, blocks, speed, setp, press = _read(bag)
    if not events:
        raise CampaignError(f'{bag}: no campaign step events: not a campaign bag (hgb-identify --window T0:T1 '
                            'selects a part of a plain record)')
    out = Path(out) if out else directory / 'export'
    out.mkdir(parents=True, exist_ok=True)
    blocks.sort(key=lambda b: b.first_index)
    files = []
    for step, (e, start, end) in sorted(windows(events).items()):
        lo, hi = start * 1e-9, np.inf if end is None else end * 1e-9
        sel = [b for b in blocks if lo <= b.stamp_ns * 1e-9 < hi]
        if not sel:
            continue
        t = np.concatenate([b.stamp_ns * 1e-9 + np.arange(b.n) / b.fs for b in sel])
        cols = {'t': t, 'x': np.concatenate([b.x for b in sel]), 'y': np.concatenate([b.y for b in sel]),
                'angle': np.concatenate([b.angle if b.angle is not None else np.full(b.n, np.nan) for b in sel]),
                'speed_rpm': _held(t, speed, 1)[:, 0]}
        sp = _held(t, setp, itf.N_ORIFICES)
        for k in range(itf.N_ORIFICES):
            cols[f'setpoint_{k + 1}'] = sp[:, k]
        for k in range(itf.N_ORIFICES):
            cols[f'pressure_{k + 1}'] = _held(t, press[k], 1)[:, 0]
        meta = {'step': step, 'label': str(e.get('label', '')), 'strategy': str(e.get('strategy', '')),
                'speed_rpm': e.get('speed_rpm', float('nan')), 'ramp': json.dumps(e.get('ramp')),
                'dwell_start_s': lo, 'dwell_end_s': float(hi) if np.isfinite(hi) else float(t[-1]),
                'sample_rate_hz': sel[0].fs, 'bag': str(bag), 'units': 't s, x y m, angle rad, speed rpm, '
                                                                      'pressures Pa absolute'}
        path = out / f'step_{step:02d}.{fmt}'
        if fmt == 'mat':
            from scipy.io import savemat
            savemat(path, {**cols, 'meta': {k: ('' if v is None else v) for k, v in meta.items()}},
                    do_compression=True, oned_as='column')
        else:
            with open(path, 'w', newline='') as f:
                for k, v in meta.items():
                    f.write(f'# {k}: {v}\n')
                w = csv.writer(f)
                w.writerow(list(cols))
                w.writerows(zip(*(np.char.mod('%.17g', c) for c in cols.values())))
        files.append({'step': step, 'path': str(path), 'samples': int(t.size), 'seconds': float(t[-1] - t[0])})
    return {'dir': str(out), 'format': fmt, 'files': files}
