"""The gas film: the modified Reynolds equation (MRE) model of the hybrid gas
bearing (the paper's section 3.1, Eqs. 5-19; ROS-free).

Modules, in import order (each imports only those above it):

* :mod:`.geometry`      the bearing, its orifices, feed pressures, the finite-volume mesh (Eq. 10)
* :mod:`.feeds`         the feed restrictors: orifice (default), compressible, paper (Eq. 8)
* :mod:`.solution`      the named results: the static solution, an assembly, a throttle node's terms
* :mod:`.pockets`       the feed volumes: open to the film, or a node between throttle and curtain
* :mod:`.problem`       :class:`FilmProblem`, what the equilibrium and the perturbation need of the MRE
* :mod:`.perturbation`  Z(s), K and D (Eqs. 15, 19), the time integration that checks them
* :mod:`.equilibrium`   the journal's equilibrium under load (Eqs. 17-18)
* :mod:`.reynolds`      the zeroth-order MRE (Eqs. 7, 9, 14, 16), assembled with the three above
* :mod:`.bearing`       :class:`BearingModel`: operating points and their cache, the API
* :mod:`.args`          the bearing options every ``hgb-model`` command shares
* :mod:`.cli`           ``hgb-model bearing``, ``bearing-plot``, ``table2``

May import: hgb_core, ``hgb_model.files`` and ``hgb_model.plots``.
"""
from .geometry import (GRAVITY, INJECTION_MODELS, MAX_GRID_CELLS, OPTIONAL_KEYS, ORIFICE_KEYS, PAPER_LOAD, Bearing, BearingError, Grid,
                       Orifice, feed_pressures, parse_grid)
from .feeds import Feed, OrificeFeed, make_feed
from .perturbation import Coefficients
from .solution import Assembly, NodeTerms, StaticSolution
from .pockets import conduction_index
from .problem import FilmProblem
from .reynolds import Reynolds
from .bearing import DEFAULT_GRID, BearingModel, OperatingPoint
from .args import (MAX_RPM, MAX_SPEEDS, add_bearing_args, bearing_from_args, inputs, model_from_args, numbers,
                   speed_range)

__all__ = ['GRAVITY', 'INJECTION_MODELS', 'MAX_GRID_CELLS', 'OPTIONAL_KEYS', 'ORIFICE_KEYS', 'PAPER_LOAD', 'Bearing', 'BearingError', 'Grid', 'Orifice',
           'feed_pressures', 'parse_grid', 'Feed', 'OrificeFeed', 'make_feed', 'Coefficients', 'Reynolds',
           'StaticSolution', 'Assembly', 'NodeTerms', 'conduction_index', 'FilmProblem', 'DEFAULT_GRID', 'BearingModel', 'OperatingPoint', 'MAX_RPM', 'MAX_SPEEDS',
           'add_bearing_args', 'bearing_from_args', 'inputs', 'model_from_args', 'numbers', 'speed_range']
