"""Probe records with a truth made by ROSS, not by this project (run in ROSS's own venv,
benchmarks/.venv-ross: ``pip install ross-rotordynamics 'plotly<6'``; the project
never imports ROSS).

    .venv-ross/bin/python benchmarks/ross_cases.py OUT_DIR [--seconds 60] [--fs 10000]
        [--decimate Q] [--cases 0,1,...] [--realization R]

Ten cases on two of ROSS's example rotors (``rotor_example``: 7 nodes, two 32.6 kg
discs; ``rotor_example_with_damping``: 34 nodes, two 2.6 kg discs) with their
bearings replaced by softer, damped, anisotropic (kyy = 1.2 kxx), cross-coupled ones
(kxy = -kyx, the destabilising sign, a share of the cross-coupling at which the
rotor would go unstable: every case is stable), at several speeds.  Per case:

- the truth: ROSS's own modal analysis (``run_modal``: natural frequency, damping
  ratio, whirl direction) of the modes in the band;
- the record: ROSS's state matrix ``rotor.A(speed)`` driven by white forces in x and
  y at the two discs and a mid-span node (independent, unit variance per sample),
  discretised exactly per mode for a force held over a sample (``q[k+1] = e^{lambda T}
  q[k] + (e^{lambda T} - 1) / lambda (w^T B F[k])``) from rest, the first five time
  constants of its slowest mode dropped (stationary from the first sample), observed
  as x and y at the first disc, with white probe noise 40 dB under each channel's rms (SNR 40 dB);
- each mode's visibility: the PSD of its own contribution at its frequency over the
  noise's (dB, the larger channel); a mode is visible at 10 dB or more.

Written: ``case_K.npz`` with t, x, y, fs, band, truth_f_hz, truth_zeta, truth_whirl
(ROSS's whirl_direction: +1 forward, -1 backward; arbitrary for a planar mode),
truth_shape (the mode's complex x and y amplitudes at the probes, from the
eigenvector of A), visibility_db, name, speed_rpm.  ``--realization R`` draws the forces
and the noise again (seed 100 + case + 1000 R; the same rotor, truth and visibility)
into ``case_K_rR.npz`` (R = 0, the default: ``case_K.npz``).  ``--decimate Q`` keeps every Q-th sample
after scipy's anti-alias filter, without t (the small records the tests use:
``--decimate 5 --cases 4,5,8`` into src/hgb_identification/test/data).
"""
import argparse
import contextlib
import io
import json
import sys
import warnings
from pathlib import Path

warnings.filterwarnings('ignore')
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    import ross as rs
import numpy as np  # noqa: E402
from ross_records import record_name  # noqa: E402  (benchmarks/ross_records.py)
from scipy.signal import decimate, lfilter, welch  # noqa: E402

#: (base rotor, k N/m, c N s/m, cross-coupling as a share of its stability limit, speed rpm, band Hz)
CASES = [
    ('rotor_example', 4e5, 300.0, 0.0, 0.0, (5.0, 400.0)),
    ('rotor_example', 4e5, 300.0, 0.5, 3000.0, (5.0, 400.0)),
    ('rotor_example', 2e5, 400.0, 0.7, 6000.0, (5.0, 400.0)),
    ('rotor_example', 1e6, 800.0, 0.3, 4000.0, (5.0, 400.0)),
    ('rotor_example', 6e5, 200.0, 0.8, 9000.0, (5.0, 400.0)),
    ('rotor_example_with_damping', 4e5, 40.0, 0.0, 0.0, (5.0, 800.0)),
    ('rotor_example_with_damping', 4e5, 60.0, 0.5, 5000.0, (5.0, 800.0)),
    ('rotor_example_with_damping', 2e5, 80.0, 0.7, 10000.0, (5.0, 800.0)),
    ('rotor_example_with_damping', 9e5, 150.0, 0.3, 8000.0, (5.0, 800.0)),
    ('rotor_example_with_damping', 3e5, 60.0, 0.8, 15000.0, (5.0, 800.0)),
]
SNR_DB = 40.0
VISIBLE_DB = 10.0


def rotor(base: str, k: float, c: float, q: float):
    ex = getattr(rs, base)()
    bearings = [rs.BearingElement(n=b.n, kxx=k, kyy=1.2 * k, kxy=q, kyx=-q, cxx=c, cyy=c) for b in ex.bearing_elements]
    return rs.Rotor(ex.shaft_elements, ex.disk_elements, bearings)


def stability_limit(base: str, k: float, c: float, w: float) -> float:
    """The cross-coupling q (N/m) at which the rotor's least-damped mode reaches zero
    damping at speed w (rad/s), by bisection on the eigenvalues of ROSS's A."""
    def unstable(q):
        # the lateral modes only: the undamped axial and torsional ones sit at Re = 0 within rounding
        r = rotor(base, k, c, q)
        lam, V = np.linalg.eig(r.A(speed=w))
        nd = r.number_dof
        lateral = np.zeros(r.ndof, bool)
        for axis in (0, 1, 3, 4):                 # x, y and the bending rotations (not z, not torsion)
            lateral[axis::nd] = True
        share = np.linalg.norm(V[:r.ndof][lateral], axis=0) / np.linalg.norm(V[:r.ndof], axis=0)
        return bool(np.any((lam.real > 1e-9 * np.abs(lam)) & (share > 0.5)))
    lo, hi = 0.0, k
    while not unstable(hi) and hi < 100 * k:
        hi *= 2
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    return lo


def case(index: int, seconds: float, fs: float, seed: int) -> dict:
    base, k, c, share, rpm, band = CASES[index]
    w = rpm * np.pi / 30
    q = share * stability_limit(base, k, c, w) if share else 0.0
    r = rotor(base, k, c, q)
    n_dof = r.ndof
    disc_nodes = [d.n for d in r.disk_elements]
    probe = disc_nodes[0]
    forced = sorted({*disc_nodes, len(r.nodes) // 2})
    dof = lambda node, axis: r.number_dof * node + axis          # noqa: E731  (ROSS: x, y, z, alpha, beta, theta)
    A = r.A(speed=w)
    M = r.M(w) if callable(r.M) else r.M
    Minv = np.linalg.inv(M)
    inputs = [dof(n, a) for n in forced for a in (0, 1)]
    B = np.vstack([np.zeros((n_dof, len(inputs))), Minv[:, inputs]])
    C = np.zeros((2, 2 * n_dof))
    C[0, dof(probe, 0)] = C[1, dof(probe, 1)] = 1.0
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    keep = np.abs(lam) > 1e-6 * np.abs(lam).max()                 # the free axial/torsional rigid-body poles: not forced
    lam, V, W = lam[keep], V[:, keep], W[keep]
    T = 1.0 / fs
    a = np.exp(lam * T)
    hold = (a - 1) / lam
    rng = np.random.default_rng(seed)
    # from rest the response builds up over its slowest lateral mode's time constants: a
    # warm-up of five of them (at most a record's length) is simulated and dropped
    lateral = np.abs(C @ V).max(axis=0) > 1e-12 * np.abs(C @ V).max()
    tau = 1 / np.min(-lam.real[lateral & (lam.real < 0)])
    warm = int(min(5 * tau, seconds) * fs)
    n = int(seconds * fs) + warm
    F = rng.standard_normal((n, len(inputs)))
    G = (W @ B) * hold[:, None]                                   # (modes, inputs)
    Cv = C @ V                                                    # (2, modes)
    # the truth: ROSS's modal analysis; each mode with its pole of A (nearest eigenvalue) and its conjugate
    modal = r.run_modal(speed=w, num_modes=2 * n_dof)
    wd = np.asarray(modal.wd)
    sel = [i for i in range(len(modal.wn)) if wd[i] > 0 and band[0] <= modal.wn[i] / (2 * np.pi) <= band[1]]
    poles = {}
    for i in sel:
        ev = -modal.damping_ratio[i] * modal.wn[i] + 1j * wd[i]
        poles[i] = (int(np.argmin(np.abs(lam - ev))), int(np.argmin(np.abs(lam - np.conj(ev)))))
    wanted = {j for pair in poles.values() for j in pair}
    y = np.zeros((n - warm, 2))
    contrib = {}                                                  # the truth modes' own outputs only
    for j in range(lam.size):
        qj = lfilter([1.0], [1.0, -a[j]], F @ G[j])                # q[k] = a q[k-1] + drive[k]
        yj = np.outer(qj[warm:], Cv[:, j])
        y += yj.real
        if j in wanted:
            contrib[j] = yj
    n -= warm
    noise_std = np.std(y, axis=0) * 10 ** (-SNR_DB / 20)
    noise = rng.standard_normal((n, 2)) * noise_std
    nper = int(4 * fs)
    f_w, _ = welch(noise[:, 0], fs, nperseg=nper)
    psd_noise = 2 * noise_std ** 2 / fs                           # one-sided, white
    truth_f, truth_z, truth_w, vis, shapes = [], [], [], [], []
    whirls = modal.whirl_direction()
    for i in sel:
        j, j2 = poles[i]
        yr = (contrib[j] + contrib[j2]).real if j2 != j else 2 * contrib[j].real
        _, P = welch(yr, fs, nperseg=nper, axis=0)
        bin_ = int(np.argmin(np.abs(f_w - wd[i] / (2 * np.pi))))
        vis.append(float(10 * np.log10(np.max(P[bin_] / psd_noise))))
        truth_f.append(float(modal.wn[i] / (2 * np.pi)))
        truth_z.append(float(modal.damping_ratio[i]))
        truth_w.append(1 if str(whirls[i]).lower().startswith('forward') else -1)
        shapes.append(Cv[:, j])                                   # (u, v) at the probes: its whirl there
    y = y + noise
    return {'t': np.arange(n) / fs, 'x': y[:, 0], 'y': y[:, 1], 'fs': fs, 'truth_shape': np.array(shapes),
            'band': np.array(band), 'truth_f_hz': np.array(truth_f),
            'truth_zeta': np.array(truth_z), 'truth_whirl': np.array(truth_w), 'visibility_db': np.array(vis),
            'name': f'{base} k={k:g} c={c:g} kxy={q:g} at {rpm:g} rpm', 'speed_rpm': rpm}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('out')
    ap.add_argument('--seconds', type=float, default=60.0)
    ap.add_argument('--fs', type=float, default=10000.0)
    ap.add_argument('--decimate', type=int, default=1)
    ap.add_argument('--cases', default=','.join(str(i) for i in range(len(CASES))))
    ap.add_argument('--realization', type=int, default=0)
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    summary = []
    for i in (int(v) for v in a.cases.split(',')):
        d = case(i, a.seconds, a.fs, seed=100 + i + 1000 * a.realization)
        if a.decimate > 1:
            d['x'], d['y'] = (decimate(d[c], a.decimate, ftype='fir') for c in ('x', 'y'))
            d['fs'] = a.fs / a.decimate
            del d['t']                               # small records: fs alone (float32 times would lose it)
        d['x'], d['y'] = d['x'].astype(np.float32), d['y'].astype(np.float32)
        np.savez_compressed(out / record_name(i, a.realization), **d)
        summary.append({'case': i, 'realization': a.realization, 'name': d['name'], 'modes_in_band': int(d['truth_f_hz'].size),
                        'visible': int(np.sum(d['visibility_db'] >= VISIBLE_DB))})
        print(json.dumps(summary[-1]), file=sys.stderr, flush=True)
    print(json.dumps(summary))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
