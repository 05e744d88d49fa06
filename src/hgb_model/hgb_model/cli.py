"""hgb-model: the MRE hybrid gas bearing model from the command line.

  hgb-model bearing       equilibrium, film force, mass flows, K and D at one speed
  hgb-model bearing-plot  PNG figures: pressure field, equilibrium locus (Fig. 16), K and D (Fig. 17)
  hgb-model table2        the paper's Table 2 analogue (quarter-bearing force) beside its MRE column
  hgb-model modes         natural frequencies, damping factors, whirl and shapes of a rotor's modes at a speed
  hgb-model campbell      the modes over speed, tracked by MAC, with the critical speeds (JSON or a PNG)
  hgb-model stability     the stability threshold speed of the rig for a strategy
  hgb-model unbalance     1x unbalance response over speed: Bode and polar plots, AF, separation margins
  hgb-model static        the shaft's deflection under gravity, the journal's eccentricity ratio
  hgb-model ucs           the undamped critical speed map with the gas bearing's K(speed) over it
  hgb-model report        the paper's dynamic results (Figs. 16-19, Tables 3-5), default and calibrated
  hgb-model calibrate     fit uncertain parameters to measured frequencies and damping factors
  hgb-model optimize      injection pressures for the best stability (one speed, or a speed range)
  hgb-model schedule      the best pressures against speed, with hysteresis (for supervisor_node)
  hgb-model study         a design study on Dask: many points of uncertain parameters, each refitted and judged
  hgb-model verdicts      the paper's conclusions judged over a study's consistent points
  hgb-model uncertainty   the thresholds' spread from the calibration's uncertainty (draws on Dask)
  hgb-model posterior     Bayesian calibration to Tables 3-4 on a surrogate of a study: thresholds' and conclusions' probabilities
  hgb-model derived       the shipped derived files (fit, draws, study): check they are current, rebuild

SI units; pressures absolute (Pa); speeds in rpm; whirl frequencies in Hz.
Bad input: a one-line error and exit code 2.
"""
from __future__ import annotations

import argparse

from hgb_core.cli_common import Parser, guarded, writable_dir, writable_file

from . import derived
from .film import cli as film_cli
from .rotor import cli as rotor_cli
from .studies import cli as studies_cli

#: Each command's output options and what they name: checked before any work starts.
OUTPUTS = {('schedule', 'out'): 'file', ('campbell', 'plot'): 'file', ('report', 'out'): 'dir',
           ('bearing-plot', 'out'): 'dir', ('calibrate', 'write'): 'dir', ('bearing', 'plot'): 'dir',
           ('modes', 'plot'): 'dir', ('unbalance', 'plot'): 'dir', ('static', 'plot'): 'dir', ('ucs', 'plot'): 'dir'}
#: The subpackages whose cli modules define hgb-model's subcommands, in help order.
PARTS = (film_cli, rotor_cli, studies_cli, derived)
COMMANDS: dict = {}


def build_parser() -> Parser:
    ap = Parser(prog='hgb-model', description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest='command', parser_class=Parser)
    ap.set_defaults(rig_load=_rig_load)          # the film commands' load: the rig rotor's statics
    for part in PARTS:
        part.add_commands(sub)
        COMMANDS.update(part.COMMANDS)
    return ap


def _rig_load():
    from .rotor import gas_bearing_load, load_yaml
    return gas_bearing_load(*load_yaml(None, 'rig_rotor.yaml'))


def main(argv=None) -> int:
    ap = build_parser()

    def run() -> int:
        a = ap.parse_args(argv)
        if a.command is None:
            ap.print_help()
            return 2
        for (command, option), kind in OUTPUTS.items():
            value = getattr(a, option, None) if a.command == command else None
            if value:
                (writable_file if kind == 'file' else writable_dir)(value, '--' + option)
        return COMMANDS[a.command](a)
    return guarded('hgb-model', run)


if __name__ == '__main__':
    raise SystemExit(main())
