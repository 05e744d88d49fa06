"""The shipped derived files (hgb_model.derived): none is stale, and staleness is
found where it is, and only there.

A stale shipped file fails the first test, naming the file, why it is stale (an
input, the model's code, a hand edit, no record) and the command that rebuilds it."""
import json
from pathlib import Path

import pytest

from hgb_core.provenance import path_record
from hgb_model import derived
from hgb_model.cli import main as model_main

ROOT = Path(__file__).resolve().parents[1]


def test_no_shipped_derived_file_is_stale():
    stale = derived.check(ROOT)
    entries = {e.name: e for e in derived.DERIVED}
    assert not stale, '\n'.join(f'{entries[n].file} is stale: {"; ".join(r)}; rebuild: {entries[n].command}'
                                for n, r in stale.items())


@pytest.fixture
def toy(tmp_path):
    """A repository of one derived JSON file, one input and one code module of its own."""
    (tmp_path / 'input.csv').write_text('a,b\n1,2\n')
    pkg = tmp_path / 'toymodel'
    pkg.mkdir()
    (pkg / 'law.py').write_text('"""The law."""\nK = 2.0  # N/m\n\n\ndef force(x):\n    """Hooke."""\n    return K * x\n')
    entry = derived.Derived('toy', 'out.json', ('input.csv',), ('toymodel.law',), lambda root, w: None, 0.0)
    (tmp_path / 'out.json').write_text(json.dumps({'value': 4.0}))
    return tmp_path, entry


def _fingerprint_of(pkg: Path) -> str:
    return derived.code_fingerprint({'toymodel.law': pkg / 'law.py'})


def test_a_record_makes_a_file_current_and_each_change_makes_it_stale(toy, monkeypatch):
    root, entry = toy
    fp = _fingerprint_of(root / 'toymodel')
    monkeypatch.setattr(derived, 'module_files', lambda mods: {'toymodel.law': root / 'toymodel' / 'law.py'})
    assert derived.stale_reasons(entry, root) == ['records no inputs (made before derived files recorded them)']
    derived.write_record(entry, root, derived.make_record(entry, root, fp))
    assert derived.stale_reasons(entry, root) == []
    # the input edited
    (root / 'input.csv').write_text('a,b\n1,3\n')
    assert derived.stale_reasons(entry, root) == ['input.csv changed since']
    (root / 'input.csv').write_text('a,b\n1,2\n')
    # a docstring or a comment reworded: the same code
    law = root / 'toymodel' / 'law.py'
    law.write_text(law.read_text().replace('Hooke.', 'Hooke\'s law, linear.').replace('# N/m', '# stiffness'))
    assert derived.stale_reasons(entry, root) == []
    # what the code computes changed
    law.write_text(law.read_text().replace('K = 2.0', 'K = 2.5'))
    assert derived.stale_reasons(entry, root) == ['the code of toymodel.law changed since']
    law.write_text(law.read_text().replace('K = 2.5', 'K = 2.0'))
    # the derived file edited by hand (its record left as it was)
    data = json.loads((root / 'out.json').read_text())
    data['value'] = 5.0
    (root / 'out.json').write_text(json.dumps(data))
    assert derived.stale_reasons(entry, root) == ['edited since it was made']


def test_a_file_that_is_not_json_keeps_its_record_beside_it(tmp_path, monkeypatch):
    (tmp_path / 'in.yaml').write_text('x: 1\n')
    (tmp_path / 'table.parquet').write_bytes(b'PAR1 rows PAR1')
    entry = derived.Derived('t', 'table.parquet', ('in.yaml',), ('hgb_core.modal',), lambda root, w: None, 0.0)
    derived.write_record(entry, tmp_path, derived.make_record(entry, tmp_path))
    side = tmp_path / 'table.parquet.derived.json'
    assert json.loads(side.read_text())['inputs'] == {'in.yaml': path_record(tmp_path / 'in.yaml')['sha256']}
    assert derived.stale_reasons(entry, tmp_path) == []
    (tmp_path / 'table.parquet').write_bytes(b'PAR1 other rows PAR1')
    assert derived.stale_reasons(entry, tmp_path) == ['edited since it was made']


def test_the_command_names_the_stale_file_and_exits_1(toy, monkeypatch, capsys):
    root, entry = toy
    monkeypatch.setattr(derived, 'DERIVED', (entry,))
    monkeypatch.setattr(derived, 'module_files', lambda mods: {'toymodel.law': root / 'toymodel' / 'law.py'})
    assert model_main(['derived', 'check', '--root', str(root)]) == 1
    out = capsys.readouterr().out
    assert 'out.json: STALE: records no inputs' in out and 'hgb-model derived rebuild toy' in out
    derived.write_record(entry, root, derived.make_record(entry, root))
    assert model_main(['derived', 'check', '--root', str(root), '--json']) == 0
    assert json.loads(capsys.readouterr().out)['stale'] == {}
    for action in ('rebuild', 'check'):
        assert model_main(['derived', action, 'nosuch', '--root', str(root)]) == 2
        assert 'unknown derived file(s) nosuch' in capsys.readouterr().err
