"""Analyses built on the rotor-bearing model (ROS-free): calibration to measured
modes, optimal injection pressures and their schedule, the paper's report.

* :mod:`.calibration`  least-squares fit of the open parameters to measured modes
* :mod:`.optimize`     the pressures that give the most stable system; a speed schedule of them
* :mod:`.report`       the paper's dynamic results (Figs. 16-19, Tables 3-5) and its conclusions
* :mod:`.study`        design studies: the study file, its design, one point's evaluation
* :mod:`.engine`       a study run on Dask distributed, resumable, into results.parquet
* :mod:`.study_plots`  a study's figures
* :mod:`.uncertainty`  the calibration's distribution carried into the thresholds and conclusions
* :mod:`.cli`          ``hgb-model report``, ``calibrate``, ``optimize``, ``schedule``

May import: hgb_core, ``hgb_model.film``, ``hgb_model.rotor`` and the helpers
``hgb_model.files``, ``hgb_model.plots``.
"""
from .calibration import (DEFAULT_NAMES, PARAMETERS, PHYSICAL, base_inputs, build, calibrate, format_fit,
                          predict, read_points, write_calibrated)
from .optimize import Objective, Optimum, optimize, schedule
from .report import conclusions, write_report
from .study import Study, StudyError, design_points, evaluate, load_study
from .engine import read_results, run_study
from .uncertainty import run_uncertainty, samples as parameter_samples, threshold_factor

__all__ = ['DEFAULT_NAMES', 'PARAMETERS', 'PHYSICAL', 'base_inputs', 'build', 'calibrate', 'format_fit',
           'predict', 'read_points', 'write_calibrated', 'Objective', 'Optimum', 'optimize', 'schedule',
           'conclusions', 'write_report', 'Study', 'StudyError', 'design_points', 'evaluate', 'load_study',
           'read_results', 'run_study', 'run_uncertainty', 'parameter_samples',
           'threshold_factor']
