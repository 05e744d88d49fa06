"""The analysis of a campaign bag (``hgb-campaign analyse``): the bag alone, read with
:class:`hgb_core.bags.BagReader` (damage tolerated and reported), gives the steps
(from ``/hgb/campaign/step``), each step's dwell record, its identified modes beside
the model's, the onset of instability of the run-ups and every ramp's 1X critical speeds, the paper's Tables 3-4 where a
step matches one of its points, and the plots."""
from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from hgb_core.errors import IdentificationError
from hgb_core.inputs import quote
from hgb_core.modal import DEFAULT_MEASURED_MODE
from hgb_core.modal import measured_mode as measured_mode_of
from hgb_core.strategy import StrategyError
from hgb_identification.steps import step_event, windows

from .errors import CampaignError

STEP_COLUMNS = ('step', 'label', 'speed_rpm', 'p1_pa', 'p2_pa', 'p3_pa', 'p4_pa', 'mode', 'frequency_hz',
                'frequency_std_hz', 'damping_factor', 'damping_std', 'whirl', 'model_frequency_hz',
                'model_damping_factor', 'method', 'impacts_found', 'impact_times_s', 'samples')
THRESHOLD_COLUMNS = ('step', 'label', 'strategy', 'onset_speed_rpm', 'onset_sigma_rpm', 'onset_kind', 'whirl_hz',
                     'whirl', 'growth_rate_per_s', 'model_threshold_rpm', 'model_range_rpm', 'note')
#: The onset's fields in a thresholds row (hgb_identification.onset.Onset.to_dict's names).
ONSET_FIELDS = ('onset_speed_rpm', 'onset_sigma_rpm', 'onset_kind', 'whirl_hz', 'whirl', 'growth_rate_per_s')
#: The shortest dwell analysed (s): an identification needs many periods of the modes.
MIN_DWELL_S = 1.0
#: A ramp from a higher to a lower speed: its 1X analysed, its onset not.
COAST_DOWN = 'a coast-down'
BAND = (20.0, 400.0)


def read_bag(bag: Path):
    from hgb_core import interfaces as itf
    from hgb_core.bags import BagReader
    from hgb_core.probe_codec import CodecError, decode_probe

    if not bag.exists():
        raise CampaignError(f'{bag}: no campaign bag')
    reader = BagReader(bag)
    events, blocks, joints, touchdowns = [], [], [], []
    contacts = None
    for m in reader.messages([itf.CAMPAIGN_STEP.name, itf.PROBE.name, itf.JOINT_STATE.name, itf.DIAGNOSTICS.name]):
        if m.topic == itf.DIAGNOSTICS.name:
            # the acquisition's touchdown count (the twin's contact_samples): a rise is a touchdown
            for st in m.msg.status:
                n = next((kv.value for kv in st.values if kv.key == 'contact_samples'), None)
                if n is not None and n.isdigit():
                    if contacts is not None and int(n) > contacts:
                        touchdowns.append(m.log_time_ns * 1e-9)
                    contacts = int(n)
            continue
        if m.topic == itf.CAMPAIGN_STEP.name:
            events.append((m.log_time_ns, step_event(m.msg)))
        elif m.topic == itf.PROBE.name:
            try:
                blocks.append((m.log_time_ns, decode_probe(m.msg)))
            except CodecError:
                continue
        elif (v := itf.rotor_velocity(m.msg)) is not None:
            st = m.msg.header.stamp
            joints.append((st.sec + 1e-9 * st.nanosec, m.log_time_ns, v * 30 / np.pi))
    return reader.damage, events, blocks, np.array(joints) if joints else np.empty((0, 3)), touchdowns


def step_blocks(blocks, t_start: int, t_end: int | None) -> list:
    """A step's probe blocks: those whose first sample's time (the block's stamp, ns) is at
    or after its dwell's event and before the next (``blocks``: (log time, block) pairs; a
    block's log time is when the recorder got it, later than its samples), in sample order:
    what the report analyses and the export writes."""
    return sorted((b for _, b in blocks if b.stamp_ns >= t_start and (t_end is None or b.stamp_ns < t_end)),
                  key=lambda b: b.first_index)


def longest_record(blocks):
    blocks = sorted(blocks, key=lambda b: b.first_index)
    parts, cur = [], [blocks[0]]
    for b in blocks[1:]:
        if b.first_index == cur[-1].next_index:
            cur.append(b)
        elif b.first_index > cur[-1].next_index:
            parts.append(cur)
            cur = [b]
    parts.append(cur)
    best = max(parts, key=lambda p: sum(b.n for b in p))
    x = np.concatenate([b.x for b in best])
    y = np.concatenate([b.y for b in best])
    angle = None if any(b.angle is None for b in best) else np.concatenate([b.angle for b in best])
    t = np.concatenate([b.stamp_ns * 1e-9 + np.arange(b.n) / b.fs for b in best])
    return x, y, angle, t, best[0].fs, len(parts)


class Models:
    """The model's modes and thresholds per (pressures, speed), cached."""

    def __init__(self):
        self._systems = {}
        self._thresholds = {}

    def system(self, pressures):
        from hgb_model.rotor import rig_system
        key = tuple(np.round(pressures, 1))
        if key not in self._systems:
            self._systems[key] = rig_system(None, pressures=list(key), reduction=12)[0]
        return self._systems[key]

    def modes(self, pressures, speed):
        return self.system(pressures).modes(float(speed), 6)

    def threshold(self, pressures):
        """The model's threshold (rpm, or None) as ``hgb-model stability`` finds it: over
        the one range (hgb_model.rotor.THRESHOLD_RANGE_RPM), whatever the ramp's."""
        from hgb_model.rotor import THRESHOLD_RANGE_RPM, threshold_fast
        key = tuple(np.round(pressures, 1))
        if key not in self._thresholds:
            self._thresholds[key] = threshold_fast(self.system(pressures), *THRESHOLD_RANGE_RPM).speed_rpm
        return self._thresholds[key]


def analyse(out, progress=False, measured_mode: str = DEFAULT_MEASURED_MODE) -> dict:
    from hgb_core.strategy import AMBIENT_PA, resolve
    out = Path(out)
    bag = out / 'bag'
    say = (lambda m: print(m, file=sys.stderr, flush=True)) if progress else (lambda m: None)
    damage, events, blocks, joints, touchdowns = read_bag(bag)
    malformed = [e for _, e in events if 'malformed' in e]
    events = [(t, e) for t, e in events if 'malformed' not in e]
    if not events and not malformed:
        raise CampaignError(f'{bag}: no campaign step events on the step topic: not a campaign bag, or a '
                            'campaign that never started a step (hgb-identify analyses a plain record)')
    report = out / 'report'
    report.mkdir(parents=True, exist_ok=True)
    models = Models()
    rows, thresholds, failures, runups, ramps = [], [], [], [], []
    wins = windows(events)
    aborted = [e for _, e in events if e.get('event') == 'aborted']
    for e in malformed:
        failures.append({'step': e.get('step', ''), 'label': '', 'reason': e['malformed']})
    for step, (e, t_start, t_end) in sorted(wins.items()):
        label = str(e.get('label', ''))
        try:
            pressures = resolve(str(e.get('strategy')), AMBIENT_PA).pressures
        except StrategyError as exc:
            failures.append({'step': step, 'label': label, 'reason': f'the step\'s strategy: {exc}'})
            rows.append(_failed({'step': step, 'label': label}, e))
            continue
        sel = step_blocks(blocks, t_start, t_end)
        say(f'  step {step} {label}: {sum(b.n for b in sel)} samples')
        base = {'step': step, 'label': label, **{f'p{k + 1}_pa': p for k, p in enumerate(pressures)},
                'samples': sum(b.n for b in sel)}
        if not sel:
            failures.append({'step': step, 'label': label, 'reason': 'no probe data in the dwell'})
            rows.append(_failed(base, e))
            continue
        try:
            _analyse_step(step, label, e, sel, base, pressures, (joints, touchdowns), models, report, rows,
                          thresholds, failures, (runups, ramps))
        except (CampaignError, IdentificationError, ValueError, KeyError, TypeError, np.linalg.LinAlgError) as exc:
            failures.append({'step': step, 'label': label, 'reason': f'not analysed: {type(exc).__name__}: '
                                                                    f'{quote(str(exc), 200)}'})
            rows.append(_failed(base, e))
    for step in sorted({e['step'] for _, e in events} - set(wins)):
        e = next(e for _, e in events if e['step'] == step)
        failures.append({'step': step, 'label': e.get('label', ''), 'reason': 'the step never reached its dwell '
                         + (f'({aborted[0].get("reason")})' if aborted else '')})
    # the plan's steps an abort left unstarted (the aborted event lists the plan's labels)
    planned = aborted[0].get('planned', []) if aborted else []
    if not isinstance(planned, list):
        planned = []
    for step in range(max({e['step'] for _, e in events}, default=0) + 1, len(planned) + 1):
        failures.append({'step': step, 'label': str(planned[step - 1]),
                         'reason': f'not run ({aborted[0].get("reason") or "aborted"})'})
    _write_csv(report / 'steps.csv', STEP_COLUMNS, rows)
    _write_csv(report / 'thresholds.csv', THRESHOLD_COLUMNS, thresholds)
    plots = _plots(report, rows, runups)
    _markdown(report / 'report.md', rows, thresholds, failures, damage, plots, measured_mode, ramps)
    return {'bag': str(bag), 'steps': rows, 'thresholds': thresholds, 'ramps': ramps, 'failures': failures,
            'bag_damage': damage.to_dict(), 'report': str(report / 'report.md')}


def _analyse_step(step, label, e, sel, base, pressures, context, models, report, rows, thresholds, failures,  # noqa: PLR0913 - keyword options of a public entry point, each documented
                  ramp_lists) -> None:
    """One step's rows (or failure), from its dwell's probe blocks; ``context``: the bag's
    joint states and the times (s) the acquisition reported a touchdown; ``ramp_lists``:
    the run-ups' onsets (for their plots) and every ramp's 1X critical speeds."""
    from .campaign_orders import ramp_criticals
    runups, ramps = ramp_lists
    from hgb_identification.identify import identify
    from hgb_identification.onset import instability_onset
    joints, touchdowns = context
    x, y, angle, t, fs, parts = longest_record(sel)
    if x.size < MIN_DWELL_S * fs:
        failures.append({'step': step, 'label': label, 'reason': f'only {x.size / fs:.3g} s of probe data: '
                         f'too short to analyse (at least {MIN_DWELL_S:g} s)'})
        rows.append(_failed(base, e))
        return
    if joints.size:
        speed_t = np.interp(t, joints[:, 0], joints[:, 2])
    else:
        speed_t = np.full(t.size, e.get('speed_rpm', 0.0))
    if 'ramp' in e:
        r = e['ramp']
        lo, hi = float(r['from']), float(r['to'])
        from hgb_model.rotor import THRESHOLD_RANGE_RPM
        row = {'step': step, 'label': label, 'strategy': e['strategy'],
               'model_range_rpm': '{:.0f}-{:.0f}'.format(*THRESHOLD_RANGE_RPM)}
        ramps.append(ramp_criticals(step, label, 'run-up' if hi > lo else 'coast-down', x, y, angle, fs))
        if hi <= lo:
            # the onset of instability is defined on a run-up: neither it nor "stable" is a result here
            thresholds.append({**row, **dict.fromkeys(ONSET_FIELDS), 'model_threshold_rpm': None,
                               'note': f'{COAST_DOWN} ({lo:.0f} to {hi:.0f} rpm): onset analysed on run-ups only'})
            return
        onset = instability_onset(x, y, fs, speed_t, angle, touchdown_times_s=[s - t[0] for s in touchdowns
                                                                               if t[0] <= s <= t[-1]])
        model_thr = models.threshold(pressures)
        found = onset.to_dict()
        outside = model_thr is not None and not lo <= model_thr <= hi
        thresholds.append({**row, **{k: found[k] for k in ONSET_FIELDS}, 'model_threshold_rpm': model_thr,
                           'note': (onset.note if onset.speed_rpm is not None else 'no onset in the ramp')
                           + (f'; model stable over {row["model_range_rpm"]} rpm' if model_thr is None else
                              f'; the model\'s threshold lies outside the ramp ({lo:.0f}-{hi:.0f} rpm)' if outside
                              else '')})
        runups.append((step, label, onset, model_thr))
        return
    speed = float(np.mean(speed_t))
    try:
        res = identify(x, y, fs, speed, angle, 'auto', BAND)
    except (IdentificationError, np.linalg.LinAlgError, ValueError) as exc:
        failures.append({'step': step, 'label': label, 'reason': f'identification failed: {exc}'})
        rows.append(_failed({**base, 'speed_rpm': speed}, e))
        return
    if not res.modes:
        failures.append({'step': step, 'label': label, 'reason': 'identification found no mode in the band'})
        rows.append(_failed({**base, 'speed_rpm': speed}, e))
        return
    if res.ssi is not None:
        from hgb_identification.plots import stabilisation_diagram
        stabilisation_diagram(res, str(report / f'step_{step}'), BAND)
    predicted = models.modes(pressures, speed)
    # the impacts' times from the step's first sample (s): the record's own start is later after a gap
    offset = t[0] - min(b.stamp_ns for b in sel) * 1e-9
    base = {**base, 'impact_times_s': ' '.join(f'{offset + k / res.fs_used:.4f}' for k in res.impacts)}
    for j, m in enumerate(res.modes, start=1):
        p = measured_mode_of(predicted, m.frequency_hz, m.whirl)        # the one rule: the model's mode of its whirl
        rows.append({**base, 'speed_rpm': speed, 'mode': j, 'frequency_hz': m.frequency_hz,
                     'frequency_std_hz': m.frequency_std_hz, 'damping_factor': m.damping_factor,
                     'damping_std': m.damping_std, 'whirl': m.whirl, 'model_frequency_hz': p.frequency_hz,
                     'model_damping_factor': p.damping_factor, 'method': res.method,
                     'impacts_found': len(res.impacts)})


def _failed(base, e):
    row = {c: '' for c in STEP_COLUMNS}
    row.update(base)
    row.setdefault('speed_rpm', e.get('speed_rpm', ''))
    row['mode'] = 'failed'
    return row


def _fmt(v):
    if isinstance(v, float):
        return f'{v:.9g}'
    return '' if v is None else str(v)


def _write_csv(path, columns, rows):
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow([_fmt(r.get(c, '')) for c in columns])


def _plots(report: Path, rows, runups) -> list[str]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    files = []
    good = [r for r in rows if r['mode'] != 'failed']
    if good:
        fig, ax = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
        for spec in sorted({tuple(r[f'p{k}_pa'] for k in range(1, 5)) for r in good}):
            rs = [r for r in good if tuple(r[f'p{k}_pa'] for k in range(1, 5)) == spec]
            name = ','.join(f'{p / 1e3:.0f}' for p in spec) + ' kPa'
            sp = [r['speed_rpm'] for r in rs]
            line = ax[0].errorbar(sp, [r['frequency_hz'] for r in rs], yerr=[r['frequency_std_hz'] for r in rs],
                                  fmt='o', label=f'identified {name}')
            c = line[0].get_color()
            ax[0].plot(sp, [r['model_frequency_hz'] for r in rs], 'x', color=c, label=f'model {name}')
            ax[1].errorbar(sp, [r['damping_factor'] for r in rs], yerr=[r['damping_std'] for r in rs], fmt='o',
                           color=c)
            ax[1].plot(sp, [r['model_damping_factor'] for r in rs], 'x', color=c)
        ax[0].set_ylabel('natural frequency (Hz)')
        ax[1].set_ylabel('damping factor (-)')
        ax[1].set_xlabel('speed (rpm)')
        ax[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(report / 'modes_vs_speed.png', dpi=110)
        plt.close(fig)
        files.append('modes_vs_speed.png')
    for step, label, onset, thr in runups:
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.semilogy(onset.speeds_rpm, onset.level * 1e6)
        if onset.speed_rpm:
            ax.axvspan(onset.speed_rpm - onset.sigma_rpm, onset.speed_rpm + onset.sigma_rpm, color='r', alpha=0.15)
            ax.axvline(onset.speed_rpm, color='r', ls='--', label=f'onset {onset.speed_rpm:.0f} +- '
                       f'{onset.sigma_rpm:.0f} rpm ({onset.kind.replace("_", " ")}, {onset.whirl} whirl at '
                       f'{onset.whirl_hz:.1f} Hz)')
        if thr:
            ax.axvline(thr, color='k', ls=':', label=f'model threshold {thr:.0f} rpm')
        ax.set_xlabel('speed (rpm)')
        ax.set_ylabel('sub-synchronous whirl amplitude (µm)')
        ax.set_title(f'step {step}: {label}')
        ax.legend()
        fig.tight_layout()
        name = f'runup_step_{step}.png'
        fig.savefig(report / name, dpi=110)
        plt.close(fig)
        files.append(name)
    return files


def _paper_points():
    from importlib import resources
    text = resources.files('hgb_model').joinpath('data/paper_tables34.csv').read_text()
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith('#')]
    return list(csv.DictReader(lines))


def _markdown(path, rows, thresholds, failures, damage, plots, measured_mode=DEFAULT_MEASURED_MODE, ramps=()):
    from hgb_core.strategy import AMBIENT_PA

    from .campaign_orders import markdown as ramps_markdown
    lines = ['# Campaign report', '', f'Bag: {damage.summary()}.', '', '## Steps', '',
             '| step | label | speed (rpm) | feed (kPa abs) | mode | f (Hz) | +- | damping | +- | whirl | '
             'model f (Hz) | model damping | method |', '|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        feed = ' '.join(f'{v / 1e3:.0f}' if isinstance(v, float) else '?' for v in (r.get(f'p{k}_pa') for k in
                                                                                   range(1, 5)))
        if r['mode'] == 'failed':
            lines.append(f'| {r["step"]} | {r["label"]} | {_fmt(r["speed_rpm"])} | {feed} | failed | | | | | | | | |')
            continue
        method = r['method'] + (f' ({r["impacts_found"]} impacts)' if r['method'] == 'decay' else '')
        lines.append(f'| {r["step"]} | {r["label"]} | {r["speed_rpm"]:.0f} | {feed} | {r["mode"]} | '
                     f'{r["frequency_hz"]:.2f} | {r["frequency_std_hz"]:.2f} | {r["damping_factor"]:.4f} | '
                     f'{r["damping_std"]:.4f} | {r["whirl"]} | {r["model_frequency_hz"]:.2f} | '
                     f'{r["model_damping_factor"]:.4f} | {method} |')
    if failures:
        lines += ['', '## Steps without a result', '']
        lines += [f'- step {f["step"]} ({f["label"]}): {f["reason"]}' for f in failures]
    paper = []
    for p in _paper_points():
        P, S = float(p['pressure_pa']), float(p['speed_rpm'])
        at = []
        for r in rows:
            if r['mode'] == 'failed':
                continue
            fed = [r[f'p{k}_pa'] for k in range(1, 5)]
            vertical = abs(fed[1] - P) < 1e3 and abs(fed[3] - P) < 1e3 and fed[0] <= AMBIENT_PA + 1 and \
                fed[2] <= AMBIENT_PA + 1
            if vertical and abs(r['speed_rpm'] - S) < 0.02 * S:
                at.append(r)
        if at:       # the identified mode the paper's number stands for, by the calibration's rule
            paper.append((P, S, measured_mode_of(at, float(p['frequency_hz']), measured_mode), p))
    if paper:
        lines += ['', '## The paper\'s Tables 3-4 (vertical pair fed)', '',
                  f'The identified mode beside each of the paper\'s numbers is the one it stands for by the rule '
                  f'`--measured-mode {measured_mode}` (hgb_core.modal.measured_mode, as hgb-model calibrate and '
                  'report); the model\'s is the mode of its whirl nearest it.', '',
                  '| feed (kPa) | speed (rpm) | f identified | f model | f paper (exp.) | f paper MRE | '
                  'damping identified | model | paper (exp.) | paper MRE |', '|---|---|---|---|---|---|---|---|---|---|']
        for P, S, r, p in paper:
            lines.append(f'| {P / 1e3:.1f} | {S:.0f} | {r["frequency_hz"]:.2f} | {r["model_frequency_hz"]:.2f} | '
                         f'{float(p["frequency_hz"]):.2f} | {float(p["mre_frequency_hz"]):.2f} | '
                         f'{r["damping_factor"]:.4f} | {r["model_damping_factor"]:.4f} | '
                         f'{float(p["damping_factor"]):.4f} | {float(p["mre_damping_factor"]):.4f} |')
    if thresholds:
        lines += ['', '## Run-ups: onset of instability', '', 'The onset: the sub-synchronous whirl tracked at its '
                  'own frequency steps up and holds (hgb_identification.onset); its sigma is the time the whirl is '
                  'marginal about it, times the ramp\'s rate.', '',
                  '| step | label | strategy | onset (rpm) | kind | whirl | growth rate (1/s) | model '
                  'threshold (rpm) |', '|---|---|---|---|---|---|---|---|']
        for t in thresholds:
            onset = (f'{t["onset_speed_rpm"]:.0f} +- {t["onset_sigma_rpm"]:.0f}' if t['onset_speed_rpm'] is not None
                     else 'not analysed' if COAST_DOWN in t.get('note', '') else 'none')
            whirl = f'{t["whirl"]} {t["whirl_hz"]:.1f} Hz' if t.get('whirl_hz') else ''
            rate = _fmt(t.get('growth_rate_per_s')) or ''
            model = _fmt(t['model_threshold_rpm']) or ('not computed' if COAST_DOWN in t.get('note', '')
                                                      else f'stable over {t["model_range_rpm"]}')
            lines.append(f'| {t["step"]} | {t["label"]} | {t["strategy"]} | {onset} | '
                         f'{(t.get("onset_kind") or "").replace("_", " ")} | {whirl} | {rate} | {model} |')
    lines += ramps_markdown(ramps)
    if plots:
        lines += ['', '## Plots', ''] + [f'![{p}]({p})' for p in plots]
    Path(path).write_text('\n'.join(lines) + '\n')
