"""The rotor: finite elements, modes, stability and the rig's rotor-bearing system
(the paper's section 3, Eqs. 1-4; ROS-free).

* :mod:`.fe`         Timoshenko beam elements, rigid discs, linear bearings, the rotor file
* :mod:`.modes`      the eigenvalue problem (Eq. 4): modes, exact complex-s eigenvalues, unbalance response
* :mod:`.stability`  the threshold speed: functions of a :class:`RotorModel`
* :mod:`.system`     the rig: the FE rotor with the MRE gas bearing at its node
* :mod:`.analysis`   mode shapes and energies, MAC tracking and critical speeds, unbalance response,
  static deflection, the undamped critical speed map
* :mod:`.figures`    their PNGs
* :mod:`.cli`        ``hgb-model modes``, ``campbell``, ``stability`` (``unbalance``, ``static``, ``ucs``:
  :mod:`.cli_analysis`)

May import: hgb_core, ``hgb_model.film`` and the helpers ``hgb_model.files``, ``hgb_model.plots``.
"""
from .fe import BearingSupport, Disc, Element, Rotor, RotorError, constant_bearing, load_yaml
from .modes import Mode, RotorModel, eigen, eigenvectors, state_matrix, whirl_direction
from . import analysis
from .analysis import gas_bearing_load
from .stability import (THRESHOLD_BELOW_HZ, THRESHOLD_MODES, THRESHOLD_RANGE_RPM, THRESHOLD_SPEEDS, FastThreshold, Threshold,
                        examined_modes, max_real_part, threshold, threshold_fast)
from .system import COEFFICIENTS, GasBearing, Predictor, rig_system

__all__ = ['BearingSupport', 'Disc', 'Element', 'Rotor', 'RotorError', 'constant_bearing', 'load_yaml', 'Mode',
           'RotorModel', 'eigen', 'eigenvectors', 'analysis', 'state_matrix', 'whirl_direction', 'FastThreshold', 'Threshold',
           'max_real_part', 'threshold', 'threshold_fast', 'THRESHOLD_BELOW_HZ', 'THRESHOLD_MODES',
           'THRESHOLD_RANGE_RPM', 'THRESHOLD_SPEEDS', 'examined_modes', 'gas_bearing_load', 'COEFFICIENTS', 'GasBearing', 'Predictor', 'rig_system']
