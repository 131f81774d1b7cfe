/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Description
    Registers the bed-aware closures of sandFoam in the run-time selection
    table of the incompressible RAS models, so that constant/turbulenceProperties
    selects them by name like any library model (RASModel twoPhaseKEpsilon;
    RASModel bedMixingLength;).
\*---------------------------------------------------------------------------*/

#include "turbulentTransportModels.H"

#include "twoPhaseKEpsilon.H"
makeRASModel(twoPhaseKEpsilon);

#include "bedMixingLength.H"
makeRASModel(bedMixingLength);
