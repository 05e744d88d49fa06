"""hgb-graph's report (ROS-free): the verdict of a run and its text for people."""
from __future__ import annotations

from hgb_core import interfaces as itf

LEVELS = ('OK', 'WARN', 'ERROR', 'STALE')


def verdict(report: dict, running: dict, tolerance: float) -> list[str]:
    """Why a run was not good (empty: it was): a node that exited badly, published no
    diagnostics or was at ERROR (or STALE) while the graph ran, no probe stream, a
    refused injection command, a model-vs-identified frequency error above
    ``tolerance``."""
    out = []
    for exe, n in report['nodes'].items():
        status = running.get(exe)
        if n['exit_code'] != 0:
            out.append(f'{exe} exited with code {n["exit_code"]}')
        if status is None:
            out.append(f'{exe} published no diagnostics')
        elif status[0] >= 2:
            out.append(f'{exe} was at {LEVELS[min(status[0], 3)]}: {status[1]}')
    if report['probe']['blocks'] == 0:
        out.append('no probe block flowed')
    inj = running.get('injection_node')
    refused = int(float((inj[2] if inj else {}).get('refused_commands', 0) or 0))
    if refused:
        out.append(f'injection_node refused {refused} command(s)')
    cmp = report['tables'].get(itf.COMPARISON.name)
    for i, e in enumerate((cmp or {}).get('frequency_error', [])):
        if abs(e) > tolerance:
            out.append(f'model vs identified frequency {cmp["frequency_model_hz"][i]:.1f} vs '
                       f'{cmp["frequency_measured_hz"][i]:.1f} Hz: {e:+.1%}, beyond the tolerance {tolerance:.0%}')
    return out


def format_report(r: dict) -> str:
    lines = [f'hgb graph ran {r["duration_s"]:.1f} s (ROS domain {r["domain_id"]})']
    for exe, n in r['nodes'].items():
        d = n['diagnostics']
        state = 'no diagnostics' if d is None else f'{LEVELS[min(d["level"], 3)]}: {d["message"]}'
        lines.append(f'  {exe:20s} exit {n["exit_code"]} after {n["stop_seconds"]:.2f} s  [{state}]')
    p = r['probe']
    fs = f'{p["sample_rate_hz"]:.0f} Hz' if p['sample_rate_hz'] else 'n/a'
    lines.append(f'  probe: {p["blocks"]} blocks at {fs}, {p["lost_samples"]} lost, '
                 f'{p["repeated_samples"]} repeated samples')
    if r['setpoint_pa']:
        lines.append('  injection setpoints (kPa abs): ' + ', '.join(f'{v / 1e3:.1f}' for v in r['setpoint_pa']))
    sens = r['nodes'].get('sensor_node', {}).get('diagnostics') or {}
    if sens.get('values', {}).get('mode_frequencies_hz'):
        v = sens['values']
        lines.append(f'  simulated rig ({v.get("backend", "")}) modes (Hz): {v["mode_frequencies_hz"]}, damping '
                     f'factor(s) {v.get("damping_factors", v.get("damping_factor"))}')
    coef = r['tables'].get(itf.BEARING_COEFFICIENTS.name)
    if coef:
        for i, f in enumerate(coef['whirl_frequency_hz']):
            lines.append(f'  model K at {f:g} Hz (MN/m): kxx {coef["kxx"][i] / 1e6:.3f} kxy {coef["kxy"][i] / 1e6:.3f} '
                         f'kyx {coef["kyx"][i] / 1e6:.3f} kyy {coef["kyy"][i] / 1e6:.3f}; '
                         f'D (N s/m): dxx {coef["dxx"][i]:.1f} dyy {coef["dyy"][i]:.1f}')
    pred = r['tables'].get(itf.MODEL_PREDICTION.name)
    if pred:
        lines.append('  model modes: ' + ', '.join(
            f'{f:.1f} Hz {"fw" if w > 0 else "bw"} (zeta {z:.3f})'
            for f, z, w in zip(pred['frequency_hz'], pred['damping_factor'], pred['whirl'])))
    modes = r['tables'].get(itf.IDENTIFIED_MODES.name)
    if modes:
        for i, f in enumerate(modes['frequency_hz']):
            lines.append(f'  identified mode: {f:.2f} +- {modes["frequency_std_hz"][i]:.2f} Hz, damping factor '
                         f'{modes["damping_factor"][i]:.3f} +- {modes["damping_std"][i]:.3f}, '
                         f'{"forward" if modes["whirl"][i] > 0 else "backward"} ({modes["window_s"][i]:.1f} s window)')
    cmp = r['tables'].get(itf.COMPARISON.name)
    if cmp:
        for i in range(len(cmp['frequency_measured_hz'])):
            lines.append(f'  model vs identified: {cmp["frequency_model_hz"][i]:.1f} vs '
                         f'{cmp["frequency_measured_hz"][i]:.1f} Hz ({cmp["frequency_error"][i]:+.1%}), damping '
                         f'{cmp["damping_model"][i]:.3f} vs {cmp["damping_measured"][i]:.3f}')
    lines += [f'  failure: {f}' for f in r.get('failures', [])]
    lines.append('result: ' + ('OK' if r['ok'] else 'FAILED'))
    return '\n'.join(lines)
