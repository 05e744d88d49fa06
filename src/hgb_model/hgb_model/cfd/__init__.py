"""The paper's CFD check of the injection zone (section 3.2, Tables 1-2) with OpenFOAM.

One orifice's quarter of the bearing, unrolled flat (the paper models the journal
surface as a plane: the 2 mm orifice is small against the 40 mm journal), cut at
the bearing's mid-plane (a symmetry plane through the orifice's centre), periodic
in the circumferential direction (the four orifices, fed alike, repeat every
90 deg):

    x  circumferential, -pi R / 4 .. +pi R / 4 (patches cyc1, cyc2), the journal
       surface moving at +Omega R (patch movingWall, y = 0);
    y  across the film, 0 .. h, then up the orifice bore to the inlet;
    z  axial, from the mid-plane (symmetryPlane, through the orifice centre) to
       the bearing's end (outlet).

Modules: :mod:`.foam` writes OpenFOAM dictionaries, :mod:`.case` the geometry,
the blockMesh mesh and the case, :mod:`.run` runs it, :mod:`.results` reads the
function objects' output and puts the MRE's force and flow for the same segment
beside it, :mod:`.turbulence` sets up laminar or RANS flow, :mod:`.gci` the mesh
study's grid convergence index, :mod:`.cores` how many MPI processes a case runs on, :mod:`.cli` is ``hgb-cfd``.
"""
from .case import DEFAULT_CELLS, T_LIMITS, CaseSpec, from_bearing_file, read_spec, write_case
from .cores import choose_processes, free_cores
from .gci import celik, mesh_study
from .mesh import CaseError, Counts
from .results import cfd_values, fitted_discharge_coefficient, force_report, mre_values
from .run import INSTALL_HINT, RunError, RunResult, available, internal_field, read_run, run_case
from .turbulence import DEFAULT as DEFAULT_TURBULENCE
from .turbulence import MODELS as TURBULENCE_MODELS
from .turbulence import gap_eddy_viscosity, transition_reynolds

__all__ = ['DEFAULT_CELLS', 'T_LIMITS', 'CaseSpec', 'from_bearing_file', 'read_spec', 'write_case', 'CaseError',
           'Counts', 'INSTALL_HINT', 'RunError', 'RunResult', 'available', 'internal_field', 'read_run', 'run_case',
           'cfd_values', 'fitted_discharge_coefficient', 'force_report', 'mre_values', 'celik', 'mesh_study',
           'DEFAULT_TURBULENCE', 'TURBULENCE_MODELS', 'gap_eddy_viscosity', 'transition_reynolds', 'choose_processes',
           'free_cores']
