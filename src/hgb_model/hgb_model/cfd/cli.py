"""hgb-cfd: the paper's CFD check of the injection zone with OpenFOAM (docs/cfd.md).

  hgb-cfd case  [--bearing FILE] --pressure PA [--speed RPM] [--eccentricity EX,EY] [--cells N]
                [--turbulence MODEL] --out DIR
  hgb-cfd run   DIR [--processes N [--exact-processes]] [--max-iterations N] [--json]
  hgb-cfd force DIR [--bearing FILE] [--json]
  hgb-cfd table2 [--turbulence MODEL[,MODEL...]] [--cells N] [--processes N] [--out DIR] [--json]
  hgb-cfd mesh-study --pressure PA [--speed RPM] [--turbulence MODEL] [--cells N] [--ratio R]
                [--out DIR] [--json]

MODEL: kEpsilon (default: the paper's model), laminar, LaunderSharmaKE, realizableKE,
RNGkEpsilon, kOmegaSST, kOmegaSSTLM (transitional) (docs/cfd.md: the near-wall
treatment and why).  table2 with several models runs each and compares their C_d.

Exit codes: 0 done (``run``: converged), 1 a run that did not converge or failed,
2 bad input or OpenFOAM missing.
"""
from __future__ import annotations

import argparse
import contextlib
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hgb_core.cli_common import Parser, finite_type, guarded, json_text
from hgb_core.paper import PAPER_LEVELS, TABLE2
from hgb_core.provenance import path_record, provenance
from hgb_model.film import Bearing, numbers

from . import turbulence as tm
from .case import DEFAULT_CELLS, SEED_TABLE1, CaseSpec, Counts, write_case
from .results import force_report, solve_cases
from .run import RunError, run_case

#: The inlet pressures a case accepts (Pa absolute): above the outlet, at most 20 bar
#: (the rig's supply is 8.5 bar).
MAX_PRESSURE = 2.0e6


def _parser() -> Parser:
    p = Parser(prog='hgb-cfd', description=__doc__.split('\n\n')[0],
               formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split('\n\n', 1)[1])
    sub = p.add_subparsers(dest='command', required=True, parser_class=Parser)
    c = sub.add_parser('case', help='write the OpenFOAM case of one orifice\'s quarter bearing')
    c.add_argument('--bearing', metavar='FILE', help='bearing YAML (default: the rig\'s)')
    c.add_argument('--pressure', type=finite_type('--pressure', 0.0, MAX_PRESSURE), required=True, metavar='PA',
                   help=f'inlet (injection) pressure, Pa absolute (at most {MAX_PRESSURE:g})')
    c.add_argument('--speed', type=finite_type('--speed', 0.0, 80000.0), default=0.0, metavar='RPM',
                   help='journal speed (default 0)')
    c.add_argument('--eccentricity', metavar='EX,EY', default='0,0', help='journal centre, m (default 0,0)')
    c.add_argument('--cells', type=int, default=DEFAULT_CELLS, metavar='N', help=f'about N cells (default {DEFAULT_CELLS})')
    c.add_argument('--orifice', type=int, default=1, metavar='K', help='the orifice the segment is centred on (default 1)')
    c.add_argument('--turbulence', default=tm.DEFAULT, choices=list(tm.MODELS), metavar='MODEL',
                   help=f'laminar or a RANS model (default {tm.DEFAULT}: docs/cfd.md says why)')
    c.add_argument('--out', required=True, metavar='DIR', help='case directory (created; not an earlier case)')
    c.add_argument('--force', action='store_true', help='replace an earlier case in --out, its results removed')
    c.add_argument('--json', action='store_true')
    r = sub.add_parser('run', help='mesh and solve a case, with progress')
    r.add_argument('case', metavar='DIR')
    r.add_argument('--processes', type=int, default=1, metavar='N',
                   help='MPI processes (default 1); fewer where the case has under 1500 cells a process or '
                        'the machine fewer cores free (said; docs/cfd.md)')
    r.add_argument('--exact-processes', action='store_true', help='run on --processes whatever the load')
    r.add_argument('--max-iterations', type=int, default=20000, metavar='N', help='iteration cap (default 20000)')
    r.add_argument('--json', action='store_true')
    f = sub.add_parser('force', help='film force and mass flows of a solved case, beside the MRE\'s')
    f.add_argument('case', metavar='DIR')
    f.add_argument('--bearing', metavar='FILE', help='bearing YAML for the MRE (default: the rig\'s)')
    f.add_argument('--json', action='store_true')
    t = sub.add_parser('table2', help='the paper\'s Table 2: paper CFD and MRE beside ours, and the fitted C_d')
    t.add_argument('--cells', type=int, default=DEFAULT_CELLS, metavar='N', help=f'about N cells (default {DEFAULT_CELLS})')
    t.add_argument('--processes', type=int, default=2, metavar='N',
                   help='processes in all: N cases run side by side, one process each (default 2)')
    t.add_argument('--turbulence', default=[tm.DEFAULT], type=_models, metavar='MODEL[,MODEL...]',
                   help=f'laminar or a RANS model, or several to compare (default {tm.DEFAULT}; '
                        f'{", ".join(tm.MODELS)})')
    t.add_argument('--bearing', metavar='FILE', help='bearing YAML (default: the rig\'s)')
    t.add_argument('--out', '--work', dest='work', metavar='DIR', help='keep the six cases here (default: a temporary directory)')
    t.add_argument('--max-iterations', type=int, default=20000, metavar='N', help='iteration cap per case (default 20000)')
    t.add_argument('--json', action='store_true')
    m = sub.add_parser('mesh-study', help='three meshes refined by a constant ratio: observed order and GCI '
                                          '(Celik et al. 2008) of the force and the mass flow')
    m.add_argument('--bearing', metavar='FILE', help='bearing YAML (default: the rig\'s)')
    m.add_argument('--pressure', type=finite_type('--pressure', 0.0, MAX_PRESSURE), required=True, metavar='PA')
    m.add_argument('--speed', type=finite_type('--speed', 0.0, 80000.0), default=0.0, metavar='RPM')
    m.add_argument('--turbulence', default=tm.DEFAULT, choices=list(tm.MODELS), metavar='MODEL')
    m.add_argument('--cells', type=int, default=DEFAULT_CELLS, metavar='N', help='the coarsest mesh (default %(default)s)')
    m.add_argument('--ratio', type=finite_type('--ratio', 1.1, 3.0), default=1.3, metavar='R',
                   help='refinement ratio of every cell count (default %(default)s)')
    m.add_argument('--processes', type=int, default=3, metavar='N', help='meshes run side by side (default 3)')
    m.add_argument('--max-iterations', type=int, default=20000, metavar='N')
    m.add_argument('--out', '--work', dest='work', metavar='DIR', help='keep the three cases here (default: a temporary directory)')
    m.add_argument('--json', action='store_true')
    return p


def _models(text: str) -> list[str]:
    """MODEL[,MODEL...]: turbulence models, each one of :data:`turbulence.MODELS`."""
    names = [t.strip() for t in text.split(',') if t.strip()]
    bad = [n for n in names if n not in tm.MODELS]
    if not names or bad or len(set(names)) < len(names):
        raise argparse.ArgumentTypeError(f'{text!r}: distinct models among {", ".join(tm.MODELS)}')
    return names


def _progress(every: int = 250):
    start = time.perf_counter()

    def show(it, res):
        if it % every == 0:
            r = '  '.join(f'{k} {v:.2e}' for k, v in res.items())
            print(f'  iteration {it:6d}  {r}  ({time.perf_counter() - start:.0f} s)', file=sys.stderr, flush=True)
    return show


def cmd_case(a) -> int:
    bearing = Bearing.from_file(a.bearing)
    ecc = numbers(a.eccentricity, 2, '--eccentricity')
    spec = CaseSpec.from_bearing(bearing, a.pressure, a.speed, ecc, a.cells, a.orifice, a.turbulence)
    out = write_case(spec, a.out, force=a.force)
    d = spec.to_dict()
    if a.json:
        print(json_text({'case': str(out), **d, 'inputs': _inputs(a)}, indent=2))
    else:
        print(f'wrote {out}: quarter bearing around orifice {spec.orifice} ({spec.orifice_angle_deg:g} deg), '
              f'half modelled (symmetry plane)')
        print(f'  film h {spec.film_thickness * 1e6:.2f} µm, bore {spec.orifice_diameter * 1e3:g} mm x '
              f'{spec.bore_length * 1e3:.3f} mm, segment {2 * spec.half_width * 1e3:.2f} x {spec.half_length * 1e3:g} mm')
        print(f'  inlet {spec.inlet_pressure / 1e3:.1f} kPa at {spec.inlet_temperature:g} K, outlet '
              f'{spec.outlet_pressure / 1e3:g} kPa at {spec.outlet_temperature:g} K, journal {spec.speed_rpm:g} rpm '
              f'({spec.surface_speed:.2f} m/s)')
        print(f'  {spec.counts.cells} cells, {spec.turbulence}; next: hgb-cfd run {out}')
    return 0


def _run_text(case, res) -> None:
    state = 'converged' if res.converged else ('FAILED: ' + res.failed if res.failed else 'NOT converged')
    print(f'{case}: {state} after {res.iterations} iterations in {res.seconds:.1f} s '
          f'({res.cells} cells, {res.processes} process{"es" if res.processes > 1 else ""})')
    if res.processes_note:
        print(f'  {res.processes_note}')
    print('  last initial residuals: ' + '  '.join(f'{k} {v:.2e}' for k, v in res.residuals.items()))
    print(f'  journal force changed by {res.force_change:.1e} (relative) over the last tenth of the iterations')
    print(f'  temperature {res.temperature_range[0]:.1f} .. {res.temperature_range[1]:.1f} K'
          + ('  (at the limiter\'s bound: not a valid solution)' if res.temperature_limited else ''))
    for w in res.mesh_warnings:
        print(f'  checkMesh: {w}')


def cmd_run(a) -> int:
    res = run_case(a.case, a.processes, a.max_iterations, progress=None if a.json else _progress(),
                   exact_processes=a.exact_processes, notice=lambda text: print(f'hgb-cfd run: {text}', file=sys.stderr))
    if a.json:
        print(json_text({**res.to_dict(), 'inputs': _inputs(a)}, indent=2))
    else:
        _run_text(a.case, res)
    return 0 if res.converged else 1


def cmd_force(a) -> int:
    rep = force_report(a.case, Bearing.from_file(a.bearing))
    if a.json:
        print(json_text({**rep, 'inputs': _inputs(a)}, indent=2))
        return 0
    print(f'{a.case}: {rep["inlet_pressure"] / 1e3:.1f} kPa, {rep["speed_rpm"]:g} rpm, {rep["cells"]} cells, '
          f'{"converged" if rep["converged"] else "NOT converged"} ({rep["iterations"]} iterations)')
    print(f'  {"":24} {"CFD":>12} {"MRE":>12}')
    print(f'  {"force on journal x, N":24} {rep["force_n"][0]:12.3f} {rep["mre_force_n"][0]:12.3f}')
    print(f'  {"force on journal y, N":24} {rep["force_n"][1]:12.3f} {rep["mre_force_n"][1]:12.3f}')
    print(f'  {"radial (film push), N":24} {rep["radial_force_n"]:12.3f} {rep["mre_radial_force_n"]:12.3f}')
    print(f'  {"mass flow in, g/s":24} {rep["mass_flow_in"] * 1e3:12.5f} {rep["mre_mass_flow"] * 1e3:12.5f}')
    print(f'  {"mass flow out, g/s":24} {rep["mass_flow_out"] * 1e3:12.5f}')
    print(f'  inlet - outlet flow: {100 * rep["mass_flow_imbalance"]:+.3f} %')
    cd = rep['fitted_discharge_coefficient']
    print(f'  MRE restrictor: C_d {rep["mre_discharge_coefficient"]:.4g} ({rep["mre_injection_model"]}); '
          + (f'C_d matching the CFD\'s flow: {cd:.4f}' if cd is not None else rep['fit_note']))
    return 0


def not_converged_reason(res) -> str:
    """Why a run is not converged, in numbers: the residuals above Table 1's targets
    (1e-4 for p, 1e-6 for the rest) at the cap, the force's drift, or the failure."""
    if res.failed:
        return f'failed: {res.failed}'
    if res.temperature_limited:
        return 'the temperature reached the limiter\'s bound'
    targets = SEED_TABLE1['residuals']
    above = [f'{k} {v:.1e} > {targets.get(k[0] if k[0] in "Uh" else k, targets["U"]):.0e}'
             for k, v in res.residuals.items() if v > targets.get(k[0] if k[0] in 'Uh' else k, targets['U'])]
    return (f'at the {res.iterations}-iteration cap the residuals stayed above the targets: {", ".join(above)}'
            + ('' if res.force_change is None or not np.isfinite(res.force_change)
               else f'; the force drifted by {res.force_change:.1e} over the last tenth'))


def table2(cells: int, processes: int, bearing: Bearing, work: Path, max_iterations: int,
           turbulence: str = tm.DEFAULT) -> dict:
    """The six Table 2 cases, ``processes`` of them side by side (each on one process:
    on these meshes that is faster than MPI within a case), progress per case."""
    t0 = time.perf_counter()
    jobs = []
    for rpm, levels in TABLE2.items():
        for bar, (paper_cfd, paper_mre) in levels.items():
            p = PAPER_LEVELS[bar]
            case = work / f'p{bar}bar_{rpm}rpm'
            write_case(CaseSpec.from_bearing(bearing, p, rpm, (0.0, 0.0), cells, turbulence=turbulence), case,
                       force=True)
            jobs.append((rpm, bar, p, paper_cfd, paper_mre, case))
    names = {job[-1]: f'{job[1]} bar, {job[0]} rpm' for job in jobs}
    solved = solve_cases([job[-1] for job in jobs], processes, max_iterations, bearing, names.get)
    done = [(job, res, rep) for job, (res, rep) in zip(jobs, solved)]
    rows = []
    for (rpm, bar, p, paper_cfd, paper_mre, case), res, rep in done:
        if rep is None:
            raise RunError(f'{case}: {res.failed}')
        row = {'speed_rpm': rpm, 'pressure_bar': bar, 'inlet_pressure': p, 'turbulence': turbulence,
               'paper_cfd_n': paper_cfd, 'paper_mre_n': paper_mre,
               'force_n': rep['radial_force_n'], 'mre_n': rep['mre_radial_force_n'],
               'mass_flow_in': rep['mass_flow_in'], 'mass_flow_out': rep['mass_flow_out'],
               'mre_mass_flow': rep['mre_mass_flow'], 'mass_flow_imbalance': rep['mass_flow_imbalance'],
               'c_d': rep['fitted_discharge_coefficient'],
               'converged': rep['converged'], 'iterations': rep['iterations'], 'seconds': res.seconds,
               'force_change': res.to_dict()['force_change'], 'residuals': res.residuals,
               'turbulence_range': res.to_dict().get('turbulence_range'),
               'eddy_viscosity_ratio': res.eddy_viscosity_ratio}
        if not row['converged']:
            row['reason'] = not_converged_reason(res)
        rows.append(row)
    cds = [r['c_d'] for r in rows if r['c_d'] is not None]
    return {'rows': rows, 'cells': Counts.for_cells(cells).cells, 'turbulence': turbulence,
            'discharge_coefficient_mean': float(np.mean(cds)) if cds else None,
            'discharge_coefficient_range': [float(min(cds)), float(max(cds))] if cds else None,
            'seconds': time.perf_counter() - t0, 'processes': processes}


def compare_models(tables: dict[str, dict]) -> dict:
    """The curtain's C_d per Table 2 case and turbulence model (``tables``: each
    model's :func:`table2`), the converged models' spread per case and over all, and
    the largest nu_t / nu each model puts in the film and at the curtain."""
    cases = []
    first = next(iter(tables.values()))
    for i, row in enumerate(first['rows']):
        by = {m: t['rows'][i] for m, t in tables.items()}
        good = [r['c_d'] for r in by.values() if r['converged'] and r['c_d'] is not None]
        cases.append({'speed_rpm': row['speed_rpm'], 'pressure_bar': row['pressure_bar'],
                      'c_d': {m: r['c_d'] for m, r in by.items()},
                      'converged': {m: r['converged'] for m, r in by.items()},
                      'spread': [min(good), max(good)] if good else None})
    good = [c for case in cases for c in ([] if case['spread'] is None else case['spread'])]
    eddy = {m: {region: max((r['eddy_viscosity_ratio'] or {}).get(region, {}).get('max', 0.0) for r in t['rows'])
                for region in ('film', 'curtain')} for m, t in tables.items() if m != 'laminar'}
    return {'cases': cases, 'discharge_coefficient_spread': [min(good), max(good)] if good else None,
            'eddy_viscosity_ratio_max': eddy}


def cmd_table2(a) -> int:
    bearing = Bearing.from_file(a.bearing)
    tables = {}
    with contextlib.nullcontext(a.work) if a.work else tempfile.TemporaryDirectory(prefix='hgb-cfd-') as root:
        for model in a.turbulence:
            work = Path(root, model) if len(a.turbulence) > 1 else Path(root)
            tables[model] = table2(a.cells, a.processes, bearing, work, a.max_iterations, model)
    if len(tables) > 1:
        return _table2_comparison(a, tables)
    out = tables[a.turbulence[0]]
    if a.json:
        print(json_text({**out, 'inputs': _inputs(a)}, indent=2))
    else:
        print(f'Quarter-bearing film force (N), paper Table 2 beside ours ({out["cells"]} cells, {out["turbulence"]}, '
              f'{out["seconds"]:.0f} s on {out["processes"]} process{"es" if out["processes"] > 1 else ""})')
        print(f'{"speed":>9} {"inlet":>9} {"paper CFD":>10} {"paper MRE":>10} {"our CFD":>9} {"our MRE":>9} '
              f'{"CFD g/s":>9} {"MRE g/s":>9} {"fit C_d":>8}')
        for r in out['rows']:
            cd = r['c_d']
            print(f'{r["speed_rpm"]:>5} rpm {r["inlet_pressure"] / 1e3:>5.1f}kPa {r["paper_cfd_n"]:>10.2f} '
                  f'{r["paper_mre_n"]:>10.2f} {r["force_n"]:>9.2f} {r["mre_n"]:>9.2f} {r["mass_flow_in"] * 1e3:>9.4f} '
                  f'{r["mre_mass_flow"] * 1e3:>9.4f} {"-" if cd is None else f"{cd:.4f}":>8}'
                  + ('' if r['converged'] else '  NOT converged'))
        if out['discharge_coefficient_mean'] is not None:
            lo, hi = out['discharge_coefficient_range']
            print(f'discharge coefficient matching our CFD\'s flow: {out["discharge_coefficient_mean"]:.4f} '
                  f'(range {lo:.4f} .. {hi:.4f})')
    for r in out['rows']:
        if not r['converged'] and not a.json:
            print(f'{r["pressure_bar"]} bar, {r["speed_rpm"]} rpm not converged: {r["reason"]}', file=sys.stderr)
    return 0 if all(r['converged'] for r in out['rows']) else 1


def _table2_comparison(a, tables: dict) -> int:
    cmp = compare_models(tables)
    ok = all(r['converged'] for t in tables.values() for r in t['rows'])
    if a.json:
        print(json_text({'models': list(tables), 'tables': tables, **cmp, 'inputs': _inputs(a)}, indent=2))
        return 0 if ok else 1
    print(f'Curtain discharge coefficient matching each model\'s CFD flow ({next(iter(tables.values()))["cells"]} cells; '
          '* not converged)')
    print(f'{"case":>17} ' + ' '.join(f'{m:>12}' for m in tables) + f' {"spread":>13}')
    for c in cmp['cases']:
        cells = ' '.join(_cd_cell(c['c_d'][m], c['converged'][m]) for m in tables)
        sp = '-' if c['spread'] is None else f'{c["spread"][0]:.3f}-{c["spread"][1]:.3f}'
        print(f'{c["pressure_bar"]:>4} bar {c["speed_rpm"]:>6} rpm {cells} {sp:>13}')
    if cmp['discharge_coefficient_spread']:
        lo, hi = cmp['discharge_coefficient_spread']
        print(f'C_d over the converged models and cases: {lo:.3f} .. {hi:.3f}')
    for m, e in cmp['eddy_viscosity_ratio_max'].items():
        print(f'{m}: nu_t/nu at most {e["film"]:.3g} in the film, {e["curtain"]:.3g} at the curtain')
    return 0 if ok else 1


def _cd_cell(cd, converged: bool) -> str:
    return ('-' if cd is None else f'{cd:.3f}').rjust(11) + (' ' if converged else '*')


def _inputs(a) -> dict:
    """What a result comes from: the command, its case (its spec's hash) or bearing file."""
    extra = {}
    case = getattr(a, 'case', None) or getattr(a, 'out', None)
    if case and (Path(case) / 'case.json').exists():
        extra['case'] = path_record(Path(case) / 'case.json')
    if getattr(a, 'bearing', None):
        extra['bearing'] = path_record(a.bearing)
    return provenance('hgb-cfd', 'hgb_model', command=a.command, **extra)


def cmd_mesh_study(a) -> int:
    from .gci import mesh_study
    bearing = Bearing.from_file(a.bearing)
    spec = CaseSpec.from_bearing(bearing, a.pressure, a.speed, (0.0, 0.0), a.cells, turbulence=a.turbulence)

    def go(work):
        print(f'three meshes from {spec.counts.cells} cells, ratio {a.ratio:g}, side by side ...', file=sys.stderr,
              flush=True)
        return mesh_study(spec, Path(work), a.ratio, a.processes, a.max_iterations, bearing)
    if a.work:
        out = go(a.work)
    else:
        with tempfile.TemporaryDirectory(prefix='hgb-cfd-') as tmp:
            out = go(tmp)
    if a.json:
        print(json_text({**out, 'inputs': _inputs(a)}, indent=2))
    else:
        print(f'mesh study, {a.pressure / 1e3:.1f} kPa, {a.speed:g} rpm, {out["turbulence"]}')
        for m in out['meshes']:
            print(f'  {m["cells"]:7d} cells: force {m["force_n"]:.3f} N, mass flow {m["mass_flow_in"] * 1e3:.5f} g/s, '
                  f'{"converged" if m["converged"] else "NOT converged"} ({m["iterations"]} iterations, '
                  f'{m["seconds"]:.0f} s)')
        for q in ('force', 'mass_flow'):
            g = out.get(q)
            if g:
                print(f'  {q}: {g["convergence"]}, observed order {g["order"] if g["order"] is None else round(g["order"], 2)}, '
                      f'extrapolated {g["extrapolated"]:.6g}, GCI (fine) {100 * g["gci_fine"]:.2f} %')
    return 0 if all(m['converged'] for m in out['meshes']) else 1


COMMANDS = {'case': cmd_case, 'run': cmd_run, 'force': cmd_force, 'table2': cmd_table2, 'mesh-study': cmd_mesh_study}


def _main(argv) -> int:
    a = _parser().parse_args(argv)
    try:
        return COMMANDS[a.command](a)
    except RunError as exc:          # a tool that failed: 1; OpenFOAM missing: 2
        print(f'hgb-cfd {a.command}: error: {exc}', file=sys.stderr)
        return 2 if 'not installed' in str(exc) else 1


def main(argv=None) -> int:
    return guarded('hgb-cfd', lambda: _main(argv), (ValueError,))


if __name__ == '__main__':
    sys.exit(main())
