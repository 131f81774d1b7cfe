"""The gas phase: the project's OpenFOAM application sandFoam, its case, and the
file exchange through which the coupler drives it one fluid step at a time.

    profile   where sandFoam and the OpenFOAM tools are, and their environment
    case      the OpenFOAM case of a scene, rendered from templates/openfoam/
    mesh      cell centres and volumes of the case's block mesh (numpy)
    exchange  the exchange directory with sandFoam: record kinds, columns, doorbells
    foamio    reading OpenFOAM ASCII fields of the time directories (docs/openfoam-io.md)
    solver    GasSolver: write_input, execute (one persistent process), step, stop, read_results
"""

from .case import CaseOptions, KEpsilonCoeffs, SolverControls, case_options, render_case
from ..runtime.exchange.records import Record
from .exchange import FROM_GAS_COLUMNS, MESH_COLUMNS, TO_GAS_COLUMNS, Exchange
from .profile import OpenFOAMProfile
from .solver import GasResults, GasSolver, GasState

__all__ = [
    "CaseOptions",
    "Exchange",
    "FROM_GAS_COLUMNS",
    "GasResults",
    "GasSolver",
    "GasState",
    "KEpsilonCoeffs",
    "MESH_COLUMNS",
    "OpenFOAMProfile",
    "Record",
    "SolverControls",
    "TO_GAS_COLUMNS",
    "case_options",
    "render_case",
]
