"""The one-line contract of every tool (hgb_core.cli_common.guarded): an error is one
line on stderr with exit code 2, never glued to a progress text; Python warnings
(numpy's RuntimeWarnings, a library's UserWarning) become one line; hgb-cfd and
hgb-record keep it too."""
import warnings
from pathlib import Path

import numpy as np

from hgb_core.cli_common import UsageError, guarded, progress_line


def lines(text):
    return [ln for ln in text.splitlines() if ln.strip()]


def test_an_error_after_progress_is_a_line_of_its_own(capsys):
    def main():
        for i in range(1, 4):
            progress_line(f'  speeds {i}/10')
        raise UsageError('the model has no equilibrium here')
    assert guarded('tool', main) == 2
    err = capsys.readouterr().err
    assert err.endswith('\ntool: error: the model has no equilibrium here\n')
    assert lines(err.split('\r')[-1]) == ['  speeds 3/10', 'tool: error: the model has no equilibrium here']


def test_warnings_become_one_line(capsys):
    def main():
        with np.errstate(all='warn'):
            for k in range(20):
                np.log(np.zeros(3) - k)                # 20 RuntimeWarnings from numpy, some repeated
        warnings.warn('Tight layout not applied', UserWarning, stacklevel=2)
        return 0
    assert guarded('tool', main) == 0
    err = lines(capsys.readouterr().err)
    assert len(err) == 1 and err[0].startswith('tool: warning: RuntimeWarning: ') and 'more)' in err[0], err


def test_deprecation_noise_of_libraries_stays_out(capsys):
    def main():
        warnings.warn('old API', DeprecationWarning, stacklevel=2)
        return 0
    assert guarded('tool', main) == 0
    assert capsys.readouterr().err == ''


def test_hgb_cfd_and_hgb_record_usage_errors_are_one_line(capsys):
    from hgb_model.cfd import cli as cfd
    assert cfd.main(['case', '--pressure', 'lots', '--out', 'x']) == 2
    err = lines(capsys.readouterr().err)
    assert len(err) == 1 and err[0].startswith('hgb-cfd: error:'), err
    assert cfd.main(['no-such-command']) == 2
    assert len(lines(capsys.readouterr().err)) == 1
    from hgb_sensors.recorder_node import cli as record
    assert record(['--out', '/tmp/hgb-never-written', '--topics', ',']) == 2
    err = lines(capsys.readouterr().err)
    assert len(err) == 1 and 'names no topic' in err[0], err


def _raise(exc):
    def main():
        raise exc
    return main


def test_exit_codes_follow_the_one_table(capsys, tmp_path, monkeypatch):
    """0 ok, 2 bad input (any HgbError, an unreadable file, memory), 3 a bug with its
    traceback in a log file the line names, 130 Ctrl-C: each on one line of stderr."""
    from hgb_core.cli_common import EXIT_BAD_INPUT, EXIT_BUG, EXIT_INTERRUPTED, EXIT_OK
    from hgb_core.errors import ModelError
    monkeypatch.setenv('ROS_LOG_DIR', str(tmp_path / 'log'))
    assert (EXIT_OK, EXIT_BAD_INPUT, EXIT_BUG, EXIT_INTERRUPTED) == (0, 2, 3, 130)
    assert guarded('tool', lambda: 0) == 0
    for exc in (ModelError('clearance must be positive'), FileNotFoundError(2, 'No such file', 'x.yaml'),
                MemoryError()):
        assert guarded('tool', _raise(exc)) == 2
        err = capsys.readouterr().err
        assert err.startswith('tool: error: ') and err.count('\n') == 1, err
    assert guarded('tool', _raise(KeyboardInterrupt())) == 130
    assert capsys.readouterr().err == 'tool: interrupted\n'

    def buggy():
        return {}['missing']
    assert guarded('tool', buggy) == 3
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'internal error' in err and 'KeyError' in err, err
    log = Path(err.rsplit('traceback in ', 1)[1].strip())
    assert log.parent == tmp_path / 'log' and 'Traceback (most recent call last)' in log.read_text()
    assert "return {}['missing']" in log.read_text()


def test_json_output_is_strict_json():
    """--json output parses with a strict parser (RFC 8259: no NaN, no Infinity): every
    non-finite number is null, numpy's scalars and arrays are numbers and lists, other
    objects go through ``default``; what json.dumps cannot take is still a TypeError."""
    import json
    import math

    import numpy as np
    import pytest

    from hgb_core.cli_common import json_text

    def strict(text):
        return json.loads(text, parse_constant=lambda c: pytest.fail(f'{c} in the JSON'))
    obj = {'a': math.nan, 'b': [1.0, math.inf, -math.inf], 'c': np.float64('nan'), 'd': np.array([1.5, np.nan]),
           'e': (np.int64(3), True, None, 'x'), 'f': {'g': np.float32(2.5)}}
    assert strict(json_text(obj)) == {'a': None, 'b': [1.0, None, None], 'c': None, 'd': [1.5, None],
                                      'e': [3, True, None, 'x'], 'f': {'g': 2.5}}
    assert strict(json_text({'p': object()}, default=lambda o: 'an object'))['p'] == 'an object'
    with pytest.raises(TypeError):
        json_text({'p': object()})
    assert json.dumps({'a': math.nan}) == '{"a": NaN}'        # what the tools printed before


def test_a_yaml_error_names_the_line_of_the_problem_whole():
    """A YAML error says the file, line and column of the problem (not of the block it sits
    in), quotes that line, and says where the block began; nothing is cut mid-word."""
    import pytest

    from hgb_core.inputs import parse_yaml
    plan = ('steps:\n  - {label: a, speed_rpm: 4000, strategy: b}\n'
            '  - {label: b, speed_rpm: 4000, strategy: [b\n  - {label: c}\n')
    with pytest.raises(ValueError) as e:
        parse_yaml(plan, 'plan.yaml')
    assert str(e.value) == ("plan.yaml:4:5: not valid YAML: expected ',' or ']', but got '{' in '- {label: c}' "
                            '(while parsing a flow sequence from line 3)')
    with pytest.raises(ValueError, match=r"^b.yaml:2:12: not valid YAML: mapping values are not allowed here in "
                                         r"'viscosity: : 3'$"):
        parse_yaml('clearance: 2.4e-5\nviscosity: : 3\n', 'b.yaml')
