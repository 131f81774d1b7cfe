/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Description
    The master's decisions, shared by every rank. In a parallel coupled run
    only the master waits for the coupler, reads and writes the exchange; it
    then tells every rank what happens next (solve the step, stop, fail with a
    message), so that all ranks take the same path. The other ranks wait for
    the decision with a sleeping poll: a blocking MPI receive would spin a core
    for the whole wait, and a coupled run's DEM needs that core. Serial: no-ops.
\*---------------------------------------------------------------------------*/

#ifndef masterDecision_H
#define masterDecision_H

#include <cstddef>
#include <string>

namespace Foam
{

//- Every rank gets the master's n values (the others sleep while they wait)
void shareFromMaster(double* values, std::size_t n);

//- Every rank gets the master's text (blocking: sent right after a decision)
void shareFromMaster(std::string& text);

} // End namespace Foam

#endif
