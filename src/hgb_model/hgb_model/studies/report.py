"""hgb-model report: the paper's dynamic results on the rig model (section 4.3-4.4):
equilibrium locus (Fig. 16), K and D over speed (Fig. 17), Campbell diagram
(Fig. 18), stability map (Fig. 19) as PNG, Tables 3, 4 and 5 as CSV and in
report.md beside the paper's numbers, with the paper's three conclusions checked.
The default files are the model calibrated to the measured Tables 3-4; Table 5
is given with the coefficients at each mode's whirl frequency and at the spin
frequency (``synchronous``); ``--calibrate`` refits the open parameters first."""
from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np
from hgb_core.cli_common import UsageError, end_progress, progress_line
from hgb_core.paper import CITATION, TABLE5

from hgb_model.studies import calibration as cal
from hgb_model.film import feed_pressures, inputs, parse_grid
from hgb_model.rotor import gas_bearing_load, threshold_fast

STRATEGIES = ('a', 'b', 'c', 'd', 'e')


def _say(msg):
    print(msg, file=sys.stderr, flush=True)


def _speeds(text):
    from hgb_model.film import speed_range
    return speed_range(text)


def run_configuration(label, values, a, out: Path, points) -> dict:
    bearing, rotor_data, source = cal.base_inputs(a.rotor, a.bearing)
    grid = parse_grid(a.grid)
    speeds = _speeds(a.speeds)
    thr_speeds = _speeds(a.threshold_speeds)
    folder = out / label
    folder.mkdir(parents=True, exist_ok=True)
    campbell, thresholds, unstable, sweeps = {}, {}, {}, {}
    sync = {}
    for i, s in enumerate(STRATEGIES, start=1):
        _say(f'[{label}] strategy {s} ({i}/5): Campbell over {len(speeds)} speeds, threshold search')
        model, bm = cal.build(values, bearing, rotor_data, source, grid, a.injection_model, s, f_max=1500.0)
        campbell[s] = model.campbell(speeds, 4, progress=_progress_bar())
        thr, mode, *_ = threshold_fast(model, thr_speeds[0], thr_speeds[-1], progress=_progress_bar())
        thresholds[s], unstable[s] = thr, mode
        smodel, _ = cal.build(values, bearing, rotor_data, source, grid, a.injection_model, s, f_max=1500.0,
                              coefficients='synchronous', bearing_model=bm)
        sync[s] = threshold_fast(smodel, thr_speeds[0], thr_speeds[-1])[0]
        feed = feed_pressures(bm.bearing, s)
        load = gas_bearing_load(cal.rotor_data_with(values, rotor_data), source)
        sweeps[s] = [bm.operating_point(float(v), feed, (100.0,), load) for v in speeds]
    from hgb_model.plots import campbell_plot, coefficients_over_speed, equilibrium_locus, stability_map
    files = [equilibrium_locus(bm, sweeps, folder), coefficients_over_speed(sweeps, 100.0, folder),
             campbell_plot(campbell, speeds, folder / 'campbell.png', f'Campbell diagram ({label})'),
             stability_map(campbell, speeds, folder / 'stability_map.png', thresholds)]
    _say(f'[{label}] Tables 3-4 at {len(points)} points')
    pred = cal.predict(points, values, bearing, rotor_data, source, grid, a.injection_model, a.pattern,
                       measured_mode=a.measured_mode)
    return {'files': files, 'thresholds': thresholds, 'unstable': unstable, 'table34': pred,
            'synchronous': sync, 'threshold_range_rpm': (float(thr_speeds[0]), float(thr_speeds[-1]))}


def _progress_bar():
    def show(i, n):
        progress_line(f'    {i}/{n}')
        if i >= n:
            end_progress()
    return show


def write_report(a) -> list[str]:
    t0 = time.perf_counter()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    points = cal.read_points(None)
    names = list(cal.DEFAULT_NAMES)
    configs = {'default': {}}
    fit = None
    if a.calibrate:
        _say(f'calibrating {", ".join(names)} to the measured Tables 3-4 ...')
        fit = cal.calibrate(points, names, a.rotor, a.bearing, parse_grid(a.grid), a.injection_model, a.pattern,
                            progress=lambda k: progress_line(f'    model evaluations {k}'),
                            measured_mode=a.measured_mode)
        end_progress()
        configs['refit'] = {k: v['fitted'] for k, v in fit['parameters'].items()}
    results = {label: run_configuration(label, values, a, out, points) for label, values in configs.items()}
    files = [f for r in results.values() for f in r['files']]
    if fit:
        files += cal.write_calibrated(fit, out / 'refit', a.bearing, a.rotor)
    made_from = {**inputs(a), 'uncertainty': getattr(a, 'uncertainty', None), 'posterior': getattr(a, 'posterior', None)}
    files += _tables(out, points, results, configs, fit, time.perf_counter() - t0, a.pattern, made_from)
    return files


CONCLUSIONS = {
    'i': 'every injection raises the threshold above no injection (b, c, d, e > a)',
    'ii': '4 bar is more stable than 8 bar, both patterns (b > d, c > e)',
    'iii': 'two opposed orifices are more stable than four, both levels (c > b, e > d)',
}


def conclusions(thr: dict) -> dict[str, bool]:
    """The paper's three Table 5 conclusions on thresholds {strategy: rpm or None};
    None (stable in the range searched) counts as above any threshold found."""
    v = {s: (np.inf if t is None else t) for s, t in thr.items()}
    return {'i': all(v[s] > v['a'] for s in 'bcde'), 'ii': v['b'] > v['d'] and v['c'] > v['e'],
            'iii': v['c'] > v['b'] and v['e'] > v['d']}


def _uncertainty(folder) -> dict | None:
    if not folder:
        return None
    import json
    path = Path(folder) / 'uncertainty.json'
    if not path.exists():
        raise UsageError(f'--uncertainty {folder}: no uncertainty.json (run hgb-model uncertainty --out {folder})')
    return json.loads(path.read_text())


def read_posterior(path, made_from: dict) -> tuple[dict | None, str]:
    """The summary of ``hgb-model posterior`` Table 5's intervals come from, and what it is:
    ``path`` a summary.json or the folder holding one; None: the shipped posterior
    (``hgb_model/data/posterior_summary.json``), only when the report's bearing and rotor
    are the shipped files it was calibrated for (else None and why not)."""
    import json
    from hgb_model.files import file_record
    if path is None:
        shipped = all(made_from[k]['sha256'] == file_record(None, f'rig_{k}.yaml')['sha256'] for k in ('bearing', 'rotor'))
        if not shipped:
            return None, 'the shipped posterior is of the shipped bearing and rotor files; give --posterior for these'
        from importlib import resources
        text, source = (resources.files('hgb_model') / 'data' / 'posterior_summary.json').read_text(), \
            'hgb_model/data/posterior_summary.json'
    else:
        f = Path(path) / 'summary.json' if Path(path).is_dir() else Path(path)
        try:
            text, source = f.read_text(), str(f)
        except OSError as exc:
            raise UsageError(f'--posterior {path}: {exc.strerror or exc} (hgb-model posterior STUDY_DIR --out DIR '
                             'writes DIR/summary.json)') from None
    try:
        s = json.loads(text)
        ok = all({'p05', 'p50', 'p95', 'p_stable'} <= set(s['thresholds'][k]) for k in STRATEGIES) and \
            all({'p', 'mc_se', 'interval'} <= set(s['conclusions'][c]) for c in CONCLUSIONS)
    except (ValueError, KeyError, TypeError):
        ok = False
    if not ok:
        raise UsageError(f'--posterior {path}: not a summary.json of hgb-model posterior (thresholds a-e with '
                         'p05, p50, p95, p_stable; conclusions i-iii with p, mc_se, interval)')
    return s, source


def posterior_section(post: dict | None, why: str) -> list[str]:
    """Table 5 as the posterior's intervals, and the conclusions' probabilities (report.md)."""
    if post is None:
        return [f'\nNo posterior intervals: {why}.']
    top = post.get('threshold_range_rpm', [None, None])[1]
    md = [f'\nWith the Bayesian calibration to Tables 3-4 (`hgb-model posterior`, {why}; measured mode '
          f'`{post.get("measured_mode", "?")}`; {post.get("sampler", {}).get("draws", "?")} draws), the thresholds\' '
          f'5 / 50 / 95 % posterior predictive quantiles (rpm; "stable": above '
          f'{"the range searched" if top is None else f"the {top:.0f} rpm searched"}):\n',
          '| strategy | paper MRE | p05 | p50 | p95 | P(stable) |', '|---|---|---|---|---|---|']
    for s in STRATEGIES:
        q = post['thresholds'][s]
        md.append(f'| {s} | {TABLE5[s]} | ' + ' | '.join('stable' if q[k] is None else f'{q[k]:.0f}'
                                                        for k in ('p05', 'p50', 'p95')) + f' | {q["p_stable"]:.2f} |')
    md.append('\nPosterior probability that each conclusion holds (95 % interval on the draws\' effective number; '
              'Monte Carlo error): ' + '; '.join(
                  f'{c} {v["p"]:.3f} ({v["interval"][0]:.3f}-{v["interval"][1]:.3f}, +-{v["mc_se"]:.3f})'
                  for c, v in post['conclusions'].items()))
    return md


def _rel(model, ref):
    return (model - ref) / ref if ref else float('nan')


def _tables(out: Path, points, results, configs, fit, seconds, pattern, made_from: dict) -> list[str]:  # noqa: C901 - one pass over a file or a run whose branches are its cases, tested case by case
    files = []
    path = out / 'table3_4.csv'
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        head = ['pressure_pa', 'speed_rpm', 'experiment_hz', 'paper_mre_hz', 'experiment_damping', 'paper_mre_damping']
        for label in results:
            head += [f'{label}_hz', f'{label}_hz_error_vs_experiment', f'{label}_damping',
                     f'{label}_damping_error_vs_experiment', f'{label}_whirl']
        w.writerow(head)
        for i, p in enumerate(points):
            row = [p['pressure_pa'], p['speed_rpm'], p['frequency_hz'], p['mre_frequency_hz'], p['damping_factor'],
                   p['mre_damping_factor']]
            for r in results.values():
                fz, zz, wh, _ = r['table34'][i]
                row += [round(fz, 3), round(_rel(fz, p['frequency_hz']), 4), round(zz, 4),
                        round(_rel(zz, p['damping_factor']), 4), wh]
            w.writerow(row)
    files.append(str(path))
    path = out / 'table5.csv'
    post, why = read_posterior(made_from.get('posterior'), made_from)
    q_names = ('p05', 'p50', 'p95', 'p_stable') if post else ()
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['strategy', 'paper_mre_rpm'] + [f'{label}_rpm' for label in results]
                   + [f'{label}_error' for label in results] + [f'{label}_unstable_mode' for label in results]
                   + [f'posterior_{q}' + ('' if q == 'p_stable' else '_rpm') for q in q_names])
        for s in STRATEGIES:
            thr = [results[label]['thresholds'][s] for label in results]
            modes = [results[label]['unstable'][s] for label in results]
            w.writerow([s, TABLE5[s]] + [('' if t is None else round(t)) for t in thr]
                       + [('' if t is None else round(_rel(t, TABLE5[s]), 4)) for t in thr]
                       + [('' if m is None else f'{m.whirl} {m.frequency_hz:.1f} Hz') for m in modes]
                       + [('' if (v := post['thresholds'][s][q]) is None else round(v, 3 if q == 'p_stable' else 0))
                          for q in q_names])
    files.append(str(path))
    md = ['# The paper\'s dynamic results on the rig model\n',
          f'Made by `hgb-model report` in {seconds:.0f} s.  Pressures absolute (the paper\'s 4, 6, 8 bar are '
          f'its CFD inlets 400, 600, 800.5 kPa); the Tables 3-4 points feed the orifices of pattern `{pattern}` '
          f'(default vertical: the two piezo actuators mounted on the rig).  The model mode reported is the one the '
          f'measured frequency stands for by the rule `--measured-mode {made_from.get("measured_mode", "nearest")}` '
          f'(docs/fidelity.md).\n',
          f'The paper: *{CITATION}* (the copy the project holds names no authors).\n',
          '## Inputs\n',
          f'`hgb-model report` {made_from["version"]}; bearing `{made_from["bearing"]["path"]}` (sha256 '
          f'`{made_from["bearing"]["sha256"][:16]}`), rotor `{made_from["rotor"]["path"]}` (sha256 '
          f'`{made_from["rotor"]["sha256"][:16]}`), grid {made_from["grid"]}, feed law '
          f'{made_from["injection_model"]}.\n']
    if fit:
        md.append('## Calibration\n')
        md.append('| parameter | default | calibrated | std | unit |\n|---|---|---|---|---|')
        for k, p in fit['parameters'].items():
            md.append(f'| {k} | {p["initial"]:.4g} | {p["fitted"]:.4g} | {p["std"]:.2g} | {p["unit"]} |')
        md.append(f'\nrms residual {fit["rms_residual_initial"]:.4f} -> {fit["rms_residual_fitted"]:.4f} '
                  f'({fit["evaluations"]} model evaluations).\n')
    md.append('## Tables 3 and 4: natural frequency (Hz) and damping factor\n')
    head = '| p (kPa) | rpm | experiment | paper MRE |' + ''.join(f' {lab} (err) |' for lab in results)
    md += [head, '|' + '---|' * (4 + len(results))]
    for i, p in enumerate(points):
        cells = [f'{p["pressure_pa"] / 1e3:.1f}', f'{p["speed_rpm"]:.0f}',
                 f'{p["frequency_hz"]:.1f} / {p["damping_factor"]:.2f}',
                 f'{p["mre_frequency_hz"]:.1f} / {p["mre_damping_factor"]:.2f}']
        for r in results.values():
            fz, zz, wh, pair = r['table34'][i]
            other = '' if pair is None else f'; pair {pair[0]:.1f} / {pair[1]:.3f}'
            cells.append(f'{fz:.1f} {wh[0]} ({_rel(fz, p["frequency_hz"]):+.1%}) / {zz:.3f}{other}')
        md.append('| ' + ' | '.join(cells) + ' |')
    paper_err = np.mean([abs(_rel(p['mre_frequency_hz'], p['frequency_hz'])) for p in points])
    md.append(f'\nMean |frequency error| against the experiment: paper MRE {paper_err:.1%}'
              + ''.join(f', {lab} {np.mean([abs(_rel(r["table34"][i][0], p["frequency_hz"])) for i, p in enumerate(points)]):.1%}'
                        for lab, r in results.items()) + '.\n')
    md.append('## Table 5: stability threshold speed (rpm)\n')
    md += ['| strategy | paper MRE |' + ''.join(f' {lab} |' for lab in results), '|' + '---|' * (2 + len(results))]
    for s in STRATEGIES:
        cells = [s, str(TABLE5[s])]
        for r in results.values():
            t, m = r['thresholds'][s], r['unstable'][s]
            lo, hi = r['threshold_range_rpm']
            cells.append(f'stable over {lo:.0f}-{hi:.0f}' if t is None else f'{t:.0f} ({_rel(t, TABLE5[s]):+.0%}, {m.whirl} '
                                                             f'{m.frequency_hz:.0f} Hz)')
        md.append('| ' + ' | '.join(cells) + ' |')
    md += posterior_section(post, why)
    unc = _uncertainty(made_from.get('uncertainty'))
    if unc:
        md.append(f'\nWith the calibration\'s uncertainty ({unc["samples"]} samples of {unc["calibration"]}, grid '
                  f'{unc["grid"]}; `hgb-model uncertainty`), the thresholds\' 5 / 50 / 95 % quantiles '
                  f'(rpm; "stable": above {unc["speeds_rpm"][1]:.0f} rpm, the range searched):\n')
        md += ['| strategy | point | p05 | p50 | p95 |', '|---|---|---|---|---|']
        for s, q in unc['thresholds'].items():
            md.append(f'| {s} | ' + ' | '.join('stable' if v is None else f'{v:.0f}'
                                               for v in (q['point'], q['p05'], q['p50'], q['p95'])) + ' |')
        md.append('\nProbability that each conclusion holds: '
                  + ', '.join(f'{c} {"n/a" if v is None else f"{v:.2f}"}' for c, v in unc['conclusions'].items()))
    for lab, r in results.items():
        lo, hi = r['threshold_range_rpm']
        md.append(f'\nSynchronous coefficients ({lab}; rpm, searched over {lo:.0f}-{hi:.0f}): '
                  + ', '.join(f'{s} {"stable" if t is None else f"{t:.0f}"}' for s, t in r['synchronous'].items()))
    md.append('\n## The paper\'s conclusions\n')
    md += ['| conclusion | paper | ' + ' | '.join(f'{lab} whirl | {lab} synchronous' for lab in results) + ' |',
           '|' + '---|' * (2 + 2 * len(results))]
    paper_c = conclusions(TABLE5)
    rows = {lab: (conclusions(r['thresholds']), conclusions(r['synchronous'])) for lab, r in results.items()}
    for key, text in CONCLUSIONS.items():
        cells = [text, 'holds' if paper_c[key] else 'fails']
        for lab in results:
            cells += ['holds' if rows[lab][0][key] else 'fails', 'holds' if rows[lab][1][key] else 'fails']
        md.append('| ' + ' | '.join(cells) + ' |')
    md.append('\n## Figures\n')
    for label, r in results.items():
        for f in r['files']:
            rel = Path(f).relative_to(out)
            md.append(f'- {label}: [{rel.name}]({rel})')
    path = out / 'report.md'
    path.write_text('\n'.join(md) + '\n')
    files.append(str(path))
    return files
