"""The rotordynamic outputs (hgb-model modes --plot, campbell's tracks and critical
speeds, unbalance, static, ucs) against closed forms, the twin's 1x and each other."""
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from hgb_model.cli import main as model_main
from hgb_model.rotor import Rotor, RotorModel
from hgb_model.rotor import analysis as an

E, G, RHO = 200e9, 77e9, 7800.0
L, D, N_EL = 1.0, 0.02, 20
RIG_ROTOR = Path(__file__).resolve().parents[1] / 'hgb_model' / 'data' / 'rig_rotor.yaml'


def beam(k_end: float, c_end: float = 0.0, discs=()) -> dict:
    """A uniform shaft on two isotropic bearings at its ends (a rotor-file mapping)."""
    return {'material': {'E': E, 'G': G, 'rho': RHO},
            'shaft': [{'length': L / N_EL, 'outer_diameter': D} for _ in range(N_EL)], 'discs': list(discs),
            'bearings': [{'node': n, 'kxx': k_end, 'kxy': 0.0, 'kyx': 0.0, 'kyy': k_end, 'cxx': c_end,
                          'cxy': 0.0, 'cyx': 0.0, 'cyy': c_end} for n in (1, N_EL + 1)]}


def section():
    A, I = np.pi * D ** 2 / 4, np.pi * D ** 4 / 64
    r = Rotor.from_dict(beam(1.0))
    return A, I, r.shear_factor(r.elements[0])


def timoshenko_pinned(n: int) -> float:
    """Natural frequency (Hz) of mode n of a simply supported Timoshenko beam: the lower
    root of ``EI a^4 - (rho A + rho I a^2 (1 + E / (kappa G))) w^2 + rho^2 I / (kappa G) w^4 = 0``, a = n pi / L."""
    A, I, kappa = section()
    a = n * np.pi / L
    c4, c2, c0 = RHO ** 2 * I / (kappa * G), -(RHO * A + RHO * I * a ** 2 * (1 + E / (kappa * G))), E * I * a ** 4
    w2 = np.roots([c4, c2, c0])
    return float(np.sqrt(np.min(w2.real))) / (2 * np.pi)


def run(capsys, argv):
    code = model_main(argv)
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out) if '--json' in argv else out


def test_pinned_pinned_timoshenko_beam_shapes_and_frequencies():
    model = RotorModel(Rotor.from_dict(beam(1e13)))
    ms = model.modes(0.0, 8)
    z = model.rotor.node_positions
    freqs = sorted({round(m.frequency_hz, 3) for m in ms})[:4]
    for n, f in enumerate(freqs, 1):
        assert f == pytest.approx(timoshenko_pinned(n), rel=2e-3)
        m = min(ms, key=lambda m: abs(m.frequency_hz - f))
        x, y = an.lateral_shape(m.shape)
        s = x if np.abs(x).max() >= np.abs(y).max() else y
        assert an.mac(s, np.sin(n * np.pi * z / L).astype(complex)) > 0.99
        assert max(np.abs(x).max(), np.abs(y).max()) <= 1 + 1e-12


def test_ucs_rigid_body_and_pinned_limits():
    """Soft bearings: the rigid shaft's bounce sqrt(2k/m) and pitch; stiff ones: the
    pinned-pinned beam."""
    rotor = Rotor.from_dict(beam(1.0))
    m = rotor.shaft_mass
    k_soft, k_stiff = 1.0, 1e12            # soft: the shaft is rigid to 1e-5 of the bounce
    soft, stiff = an.ucs(rotor, [k_soft, k_stiff], 4)
    assert soft[0] == pytest.approx(np.sqrt(2 * k_soft / m) / (2 * np.pi), rel=1e-5)
    # pitch: k L^2 / 2 against the rod's m L^2 / 12 and its sections' rotary inertia m D^2 / 16
    pitch = np.sqrt(k_soft * L ** 2 / 2 / (m * L ** 2 / 12 + m * D ** 2 / 16))
    assert soft[1] == pytest.approx(pitch / (2 * np.pi), rel=1e-5)
    for n in (1, 2):
        assert stiff[n - 1] == pytest.approx(timoshenko_pinned(n), rel=2e-3)


def test_static_deflection_is_the_beam_formula(tmp_path, capsys):
    """Simply supported, own weight q = rho A g: midspan 5 q L^4 / (384 E I) plus the
    shear part q L^2 / (8 kappa G A); the reactions carry the weight."""
    path = tmp_path / 'beam.yaml'
    path.write_text(yaml.safe_dump(beam(1e13)))
    out = run(capsys, ['static', '--rotor', str(path), '--speed', '0', '--json'])
    A, I, kappa = section()
    q = RHO * A * an.GRAVITY
    want = 5 * q * L ** 4 / (384 * E * I) + q * L ** 2 / (8 * kappa * G * A)
    mid = N_EL // 2
    assert -out['y_m'][mid] == pytest.approx(want, rel=2e-3)
    assert sum(r['force_n'][1] for r in out['reactions']) == pytest.approx(q * L, rel=1e-9)
    assert out['journal'] is None                      # no gas bearing on this rotor


def test_rig_static_and_journal(capsys, tmp_path):
    out = run(capsys, ['static', '--speed', '4000', '--strategy', 'b', '--json', '--plot', str(tmp_path)])
    gas = next(r for r in out['reactions'] if r['kind'] == 'gas')
    assert sum(r['force_n'][1] for r in out['reactions']) == pytest.approx(out['weight_n'], rel=1e-6)
    assert gas['force_n'][1] > 0 and 0 < out['journal']['eccentricity_ratio'] < 1
    assert out['journal']['load_n'][1] == pytest.approx(-gas['force_n'][1], rel=1e-6)
    assert Path(out['plot']).stat().st_size > 10000


def test_modes_json_has_shapes_and_energy_and_plots(capsys, tmp_path):
    out = run(capsys, ['modes', '--speed', '4000', '--strategy', 'b', '--count', '3', '--json', '--plot',
                       str(tmp_path)])
    assert len(out['plots']) == 3 and all(Path(p).stat().st_size > 10000 for p in out['plots'])
    for m in out['modes']:
        x = np.array(m['shape']['x']) @ [1, 1j]
        y = np.array(m['shape']['y']) @ [1, 1j]
        assert len(x) == len(m['shape']['z']) == 18
        assert (np.abs(x + 1j * y) + np.abs(x - 1j * y)).max() / 2 == pytest.approx(1.0)
        share = m['kinetic_energy_share']
        assert share['rotor'] + share['bearings'] == pytest.approx(1.0)
        assert m['log_decrement'] == pytest.approx(2 * np.pi * m['damping_factor'] /
                                                   np.sqrt(1 - m['damping_factor'] ** 2))


def light_damping_rotor(tmp_path) -> str:
    d = yaml.safe_load(RIG_ROTOR.read_text())
    d['bearings'] = [{'node': 7, 'kxx': 8e6, 'kxy': 0.0, 'kyx': 0.0, 'kyy': 8e6, 'cxx': 20.0, 'cxy': 0.0,
                      'cyx': 0.0, 'cyy': 20.0},
                     {'node': 15, 'kxx': 3e6, 'kxy': 0.0, 'kyx': 0.0, 'kyy': 3e6, 'cxx': 20.0, 'cxy': 0.0,
                      'cyx': 0.0, 'cyy': 20.0}]
    path = tmp_path / 'light.yaml'
    path.write_text(yaml.safe_dump(d))
    return str(path)


def test_critical_speeds_are_where_the_unbalance_response_peaks(capsys, tmp_path):
    """Light damping: each forward 1x crossing of the Campbell diagram is a peak of the
    unbalance response (a forward force excites the forward modes), within 1 %."""
    rotor = light_damping_rotor(tmp_path)
    camp = run(capsys, ['campbell', '--rotor', rotor, '--speeds', '0:20000:250', '--count', '4', '--json',
                        '--plot', str(tmp_path / 'c.png')])
    fwd = [c['speed_rpm'] for c in camp['critical_speeds'] if c['order'] == 1 and c['whirl'] == 'forward']
    assert fwd, camp['critical_speeds']
    unb = run(capsys, ['unbalance', '--rotor', rotor, '--speeds', '2000:20000:25', '--unbalance', '2@2', '--json',
                       '--plot', str(tmp_path)])
    peaks = [p['speed_rpm'] for p in unb['peaks']]
    for c in fwd:
        assert min(abs(p / c - 1) for p in peaks) < 0.01, (c, peaks)
    big = max(unb['peaks'], key=lambda p: p['amplitude_m'])
    assert big['amplification_factor'] > 10                        # light damping: a sharp peak
    assert (tmp_path / 'c.png').stat().st_size > 10000 and len(unb['plots']) == 2


def test_unbalance_response_is_the_twins_1x(capsys, tmp_path):
    """At 6000 rpm, strategy b: the command's amplitude and phase at the probes equal the
    1x fitted to a twin record (20 g mm, no forcing, no noise), within 1 % and 1 deg."""
    from hgb_model.twin.cli import main as twin_main
    rec = tmp_path / 'u.npz'
    assert twin_main(['--speed', '6000', '--strategy', 'b', '--duration', '2', '--unbalance', '20', '--forcing', '0',
                      '--noise', '0', '--out', str(rec), '--json']) == 0
    capsys.readouterr()
    d = np.load(rec)
    phase = np.unwrap(d['angle']) + np.pi / 1024                    # the encoder's quantisation, centred
    basis = np.column_stack([np.cos(phase), -np.sin(phase), np.cos(2 * phase), np.sin(2 * phase),
                             np.ones_like(phase)])
    out = run(capsys, ['unbalance', '--strategy', 'b', '--speeds', '5900:6100:100', '--unbalance', '20@2', '--json'])
    k = out['speeds_rpm'].index(6000.0)
    for ch in ('x', 'y'):
        c, *_ = np.linalg.lstsq(basis, d[ch], rcond=None)
        fit = c[0] + 1j * c[1]
        got = out['probe'][ch]['amplitude_m'][k] * np.exp(1j * np.radians(out['probe'][ch]['phase_deg'][k]))
        assert abs(got) == pytest.approx(abs(fit), rel=0.01)
        assert abs(np.degrees(np.angle(got / fit))) < 1.0


def test_tracking_follows_shapes_not_sort_order():
    """Two modes whose frequencies cross keep their tracks (MAC), where sorting by
    frequency would swap them."""
    a, b = np.array([1, 0, 0, 0] * 3, complex), np.array([0, 1, 0, 0] * 3, complex)

    def mode(f, shape):
        return an.Mode(complex(-1.0, 2 * np.pi * f), shape, 'forward')
    res = [sorted([mode(100 + 10 * k, a), mode(130 - 10 * k, b)], key=lambda m: m.frequency_hz) for k in range(4)]
    tracks = an.track_modes(res)
    assert len(tracks) == 2
    for t in tracks:
        shapes = {int(np.argmax(np.abs(m.shape[:2]))) for m in t.modes}
        assert len(shapes) == 1                                      # one shape along each track


@pytest.mark.parametrize('argv, message', [
    (['unbalance', '--speeds', '1000:5000:500', '--unbalance', '2at2'], 'malformed unbalance'),
    (['unbalance', '--speeds', '1000:5000:500', '--unbalance', '2@99'], 'nodes 1..18'),
    (['unbalance', '--speeds', '1000:5000:500', '--operating', 'fast'], 'malformed --operating'),
    (['ucs', '--stiffness', '1e9:1e5:10'], 'LO < HI'),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    assert model_main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
