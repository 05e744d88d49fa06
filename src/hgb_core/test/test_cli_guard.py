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
        warnings.warn('Tight layout not applied', UserWarning)
        return 0
    assert guarded('tool', main) == 0
    err = lines(capsys.readouterr().err)
    assert len(err) == 1 and err[0].startswith('tool: warning: RuntimeWarning: ') and 'more)' in err[0], err


def test_deprecation_noise_of_libraries_stays_out(capsys):
    def main():
        warnings.warn('old API', DeprecationWarning)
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
