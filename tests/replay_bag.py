"""The replay tests' bag: the twin at 4000 rpm, strategy d (two modes 4 % apart; b's
pair lies 0.1 Hz apart, a whirl no record resolves), 30 s, with what hgb-identify
finds in it offline and the parameter file that plays it back at 3x real time."""
import json


def twin_bag(tmp_path, capsys):
    """(bag directory, hgb-identify's modes of it, the replay parameter file)."""
    from hgb_identification.cli import main as identify_main
    from hgb_model.twin.cli import main as twin_main
    bag = tmp_path / 'twin'
    assert twin_main(['--speed', '4000', '--strategy', 'd', '--duration', '30', '--out', str(bag), '--json']) == 0
    capsys.readouterr()
    assert identify_main([str(bag), '--json']) == 0
    offline = json.loads(capsys.readouterr().out)['modes']
    params = tmp_path / 'replay.yaml'
    params.write_text(f'sensor_node:\n  ros__parameters:\n    backend: replay\n    replay.bag: {bag}\n'
                      '    replay.rate: 3.0\nidentification_node:\n  ros__parameters:\n    window: 8.0\n')
    return bag, offline, params
