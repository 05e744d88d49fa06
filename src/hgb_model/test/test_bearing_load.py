"""The gas bearing's load is the rotor's static reaction there: against a moment
balance worked by hand from the rotor file (element and disc weights at their
positions), on the shipped rotor and on one with a heavier disc, in every model that
loads the film (rig_system, the calibration's build, the twin, model_node's
predictor, ``hgb-model static``)."""
import copy
import json

import numpy as np
import pytest

from hgb_model.cli import main as model_main
from hgb_model.film import GRAVITY, PAPER_LOAD
from hgb_model.rotor import Predictor, gas_bearing_load, load_yaml, rig_system
from hgb_model.studies import base_inputs, build
from hgb_model.twin import TwinModel


def moment_balance(data: dict) -> float:
    """The gas bearing's upward reaction (N) of a rotor on two supports from statics:
    sum of moments about the other bearing.  Elements' weight at their midpoints."""
    rho = float(data['material']['rho'])
    z = np.concatenate([[0.0], np.cumsum([float(e['length']) for e in data['shaft']])])
    weights = []
    for k, e in enumerate(data['shaft']):
        do, di = float(e['outer_diameter']), float(e.get('inner_diameter', 0.0))
        weights.append((rho * np.pi / 4 * (do ** 2 - di ** 2) * float(e['length']) * GRAVITY, (z[k] + z[k + 1]) / 2))
    weights += [(float(d['mass']) * GRAVITY, z[int(d['node']) - 1]) for d in data.get('discs') or []]
    gas = next(b for b in data['bearings'] if b.get('type') == 'gas')
    other = next(b for b in data['bearings'] if b.get('type') != 'gas')
    zg, zo = z[gas['node'] - 1], z[other['node'] - 1]
    return sum(w * (zo - zw) for w, zw in weights) / (zo - zg)


def test_the_load_is_the_rotors_static_reaction():
    data, source = load_yaml(None, 'rig_rotor.yaml')
    expected = moment_balance(data)
    load = gas_bearing_load(data, source)
    assert load[0] == pytest.approx(0.0, abs=1e-9)
    assert -load[1] == pytest.approx(expected, rel=1e-3)
    assert -load[1] < -PAPER_LOAD[1]                   # the paper's 4 kg exceeds the rotor's weight
    heavier = copy.deepcopy(data)
    heavier['discs'][0]['mass'] = float(heavier['discs'][0]['mass']) + 0.5
    moved = gas_bearing_load(heavier, source)
    assert -moved[1] == pytest.approx(moment_balance(heavier), rel=1e-3) and moved[1] < load[1]


def test_every_model_loads_the_film_with_it(capsys):
    data, source = load_yaml(None, 'rig_rotor.yaml')
    exact = gas_bearing_load(data, source)
    load = pytest.approx(exact, abs=1e-9)
    _, gas = rig_system(None, strategy='b', grid='24x8', reduction=12)
    assert gas.load == load
    bearing, rotor_data, src = base_inputs(None, None)
    model, _ = build({}, bearing, rotor_data, src, (24, 8), None, 'b')
    assert next(b for b in model.rotor.bearings if b.kind == 'gas').coefficients.load == load
    assert TwinModel(grid=(24, 8)).load == load
    assert Predictor(gas.model).load == load
    assert model_main(['static', '--speed', '4000', '--strategy', 'b', '--grid', '24x8', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    reaction = next(r['force_n'] for r in out['reactions'] if r['kind'] == 'gas')
    assert out['journal']['load_n'] == pytest.approx(list(exact), abs=1e-9) and [-v for v in reaction] == pytest.approx(list(exact), rel=1e-6)
