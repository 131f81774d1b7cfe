/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Description
    Where the steps of a coupled run went: cumulative wall-clock seconds of
    each phase (and the CPU seconds burnt waiting), written at the end as
    <case>/timings.sandFoam.json for the Python side.
\*---------------------------------------------------------------------------*/

#ifndef couplingProfile_H
#define couplingProfile_H

#include "sandExchange.H"

#include <string>

namespace Foam
{

struct couplingTimes
{
    //- fluid steps solved in coupled mode
    long steps = 0;
    double wait = 0;
    double cpuWait = 0;
    double read = 0;
    double setFields = 0;
    double solve = 0;
    double timeDirectory = 0;
    double write = 0;
};

//- Write the timings atomically (whole or not at all: a full disk leaves no
//  file rather than an empty one); the wake-ups are those of the inbox bell
void writeCouplingProfile
(
    const std::string& path,
    const couplingTimes& times,
    const sandExchange::Doorbell& inbox
);

} // End namespace Foam

#endif
