"""Modified Reynolds equation model of the hybrid gas bearing and finite-element rotor
model; online predictions of the rotor's modes (ROS-free but for ``model_node``).

Subpackages, each one concern, with a short ``__init__`` naming what the rest of the
project uses (``tests/test_layout.py`` holds the import order):

* :mod:`.film`     the gas film: the MRE, its feeds and pockets, K, D, Z(s)
* :mod:`.rotor`    the FE rotor, its modes, stability, the rig's rotor-bearing system (imports film)
* :mod:`.cfd`      the paper's CFD check of the injection zone with OpenFOAM (imports film)
* :mod:`.twin`     the digital twin and its sensor backend (imports film, rotor)
* :mod:`.studies`  calibration, optimal pressures and their schedule, the paper's report (imports film, rotor)

Top level: :mod:`.cli` (``hgb-model``, composing the subpackages' ``cli`` modules),
:mod:`.model_node`, and the helpers :mod:`.files`, :mod:`.plots` and :mod:`.divergence` (a
rotor-bearing model's real roots) that any layer may use.
"""
