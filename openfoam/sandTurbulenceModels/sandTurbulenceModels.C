/*---------------------------------------------------------------------------*\
    sandTurbulenceModels -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Library
    libsandTurbulenceModels

Description
    The bed-aware closures, registered in the run-time selection table of the
    incompressible RAS models, so that constant/turbulenceProperties selects
    them by name like any library model (RASModel twoPhaseKEpsilon;
    RASModel bedMixingLength;). sandFoam is linked with the library; a stock
    solver loads it with
        libs ("libsandTurbulenceModels.so");
    in system/controlDict (its directory on LD_LIBRARY_PATH).
\*---------------------------------------------------------------------------*/

#include "turbulentTransportModels.H"

#include "twoPhaseKEpsilon.H"
makeRASModel(twoPhaseKEpsilon);

#include "bedMixingLength.H"
makeRASModel(bedMixingLength);
