"""Analyses built on the rotor-bearing model (ROS-free): calibration to measured
modes, optimal injection pressures and their schedule, the paper's report.

* :mod:`.calibration`  least-squares fit of the open parameters to measured modes
* :mod:`.optimize`     the pressures that give the most stable system; a speed schedule of them
* :mod:`.report`       the paper's dynamic results (Figs. 16-19, Tables 3-5) and its conclusions
* :mod:`.study`        design studies: the study file, one point's evaluation
* :mod:`.design`       a study's parameters and designs (grid, LHS, Sobol), a point set in the files
* :mod:`.consistency`  "consistent with Tables 3-4": the chi-square and its standard deviations
* :mod:`.jacobian`     the Broyden-updated Jacobian of the study's refits
* :mod:`.verdicts`     the conclusions over a study's consistent region, future measurements' effect
* :mod:`.engine`       a study run on Dask distributed, resumable, into results.parquet
* :mod:`.study_plots`  a study's figures
* :mod:`.uncertainty`  the calibration's distribution carried into the thresholds and conclusions
* :mod:`.cli`          ``hgb-model report``, ``calibrate``, ``optimize``, ``schedule``, ``study``, ``verdicts``

May import: hgb_core, ``hgb_model.film``, ``hgb_model.rotor`` and the helpers
``hgb_model.files``, ``hgb_model.plots``.
"""
from .calibration import (
    DEFAULT_NAMES,
    PARAMETERS,
    PHYSICAL,
    base_inputs,
    bearing_data_with,
    build,
    calibrate,
    format_fit,
    predict,
    read_points,
    rotor_data_with,
    write_calibrated,
)
from .consistency import SCALE, Sigma, chi_square, consistent, frequency_scatter, limit
from .design import apply
from .engine import IDENTITY, ONE_THREAD, read_results, results_identity, run_study
from .jacobian import BroydenJacobian
from .margin import default_thresholds, posterior_factor, posterior_ratios
from .optimize import Objective, Optimum, optimize, schedule
from .posterior import PRIORS, SIGMA_ZETA, Likelihood, Posterior, Prior
from .posterior_run import PosteriorError, implausible, predictive_check, read_study_dir, run_posterior, surrogate_of
from .posterior_run import sample as sample_posterior
from .report import conclusions, posterior_section, read_posterior, write_report
from .study import Study, StudyError, design_points, evaluate, load_study, observable_columns, row_files
from .surrogate import STABLE_MARGIN, Surrogate
from .surrogate import train as train_surrogate
from .uncertainty import run_uncertainty, threshold_factor, write_ratios
from .uncertainty import samples as parameter_samples
from .verdicts import (
    MEASUREMENTS,
    Measurement,
    measurement_effect,
    probability,
    small_sample_warning,
    summarize,
    tail_warning,
    wilson,
)

__all__ = ['DEFAULT_NAMES', 'PARAMETERS', 'PHYSICAL', 'base_inputs', 'build', 'calibrate', 'format_fit',
           'predict', 'read_points', 'write_calibrated', 'Objective', 'Optimum', 'optimize', 'schedule',
           'conclusions', 'write_report', 'Study', 'StudyError', 'design_points', 'evaluate', 'load_study',
           'read_results', 'results_identity', 'IDENTITY', 'run_study', 'run_uncertainty', 'parameter_samples',
           'threshold_factor', 'bearing_data_with', 'rotor_data_with', 'SCALE', 'Sigma', 'chi_square', 'consistent',
           'frequency_scatter', 'limit', 'apply', 'BroydenJacobian', 'ONE_THREAD', 'MEASUREMENTS', 'Measurement', 'measurement_effect', 'summarize', 'wilson', 'probability', 'small_sample_warning', 'tail_warning', 'predictive_check', 'read_posterior', 'posterior_section', 'row_files', 'write_ratios', 'observable_columns',
           'PRIORS', 'SIGMA_ZETA', 'Likelihood', 'Posterior', 'Prior', 'PosteriorError', 'run_posterior', 'Surrogate', 'read_study_dir', 'implausible', 'sample_posterior', 'surrogate_of', 'STABLE_MARGIN',
           'train_surrogate', 'default_thresholds', 'posterior_factor', 'posterior_ratios']
