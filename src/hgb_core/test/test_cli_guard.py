"""The one-line contract of every tool (hgb_core.cli_common.guarded): an error is one
line on stderr with exit code 2, never glued to a progress text; Python warnings
(numpy's RuntimeWarnings, a library's UserWarning) become one line; hgb-cfd and
hgb-record keep it too."""
import warnings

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
