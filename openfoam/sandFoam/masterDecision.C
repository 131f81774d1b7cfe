/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)
\*---------------------------------------------------------------------------*/

#include "masterDecision.H"
#include "Pstream.H"
#include "UIPstream.H"
#include "UOPstream.H"
#include "string.H"

#include <algorithm>
#include <ctime>

namespace
{

const int decisionTag = 30518;

void sleepMicroseconds(long us)
{
    timespec ts;
    ts.tv_sec = us/1000000;
    ts.tv_nsec = (us % 1000000)*1000;
    nanosleep(&ts, nullptr);
}

} // namespace


void Foam::shareFromMaster(double* values, const std::size_t n)
{
    if (!Pstream::parRun())
    {
        return;
    }
    const std::streamsize bytes = std::streamsize(n*sizeof(double));
    if (Pstream::master())
    {
        for (label proci = 1; proci < Pstream::nProcs(); ++proci)
        {
            UOPstream::write
            (
                UPstream::commsTypes::scheduled, proci,
                reinterpret_cast<const char*>(values), bytes, decisionTag
            );
        }
        return;
    }
    const label request = UPstream::nRequests();
    UIPstream::read
    (
        UPstream::commsTypes::nonBlocking, Pstream::masterNo(),
        reinterpret_cast<char*>(values), bytes, decisionTag
    );
    // short naps first (a decision during a fast step), up to 1 ms (a long wait)
    long nap = 20;
    while (!UPstream::finishedRequest(request))
    {
        sleepMicroseconds(nap);
        nap = std::min(2*nap, 1000L);
    }
    UPstream::waitRequests(request);
}


void Foam::shareFromMaster(std::string& text)
{
    if (!Pstream::parRun())
    {
        return;
    }
    string s(text);
    Pstream::scatter(s);
    text = s;
}
