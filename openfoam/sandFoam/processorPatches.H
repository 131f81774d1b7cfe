/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Description
    evaluateProcessorPatches(field): the values of a field's processor (and
    processorCyclic) patches from the neighbouring ranks' cells, once, after
    the field is read. decomposePar does not always write them right: with a
    periodic x cut into ranks, a processorCyclic patch can be written with the
    rank's own cell values, and the first step of a parallel restart would see
    wrong neighbours (measured: U off by 0.4 % after one step, from alpha's old
    time in the flux's ddt correction and U's gradient). The other patches keep
    the values read (fixedShearStress's written value, for one).
\*---------------------------------------------------------------------------*/

#ifndef processorPatches_H
#define processorPatches_H

#include "GeometricField.H"
#include "processorFvPatch.H"

namespace Foam
{

template<class GeoField>
void evaluateProcessorPatches(GeoField& field)
{
    if (!Pstream::parRun())
    {
        return;
    }
    auto& bf = field.boundaryFieldRef();
    const auto commsType = UPstream::commsTypes::nonBlocking;
    const label start = UPstream::nRequests();
    forAll(bf, patchi)
    {
        if (isA<processorFvPatch>(bf[patchi].patch()))
        {
            bf[patchi].initEvaluate(commsType);
        }
    }
    UPstream::waitRequests(start);
    forAll(bf, patchi)
    {
        if (isA<processorFvPatch>(bf[patchi].patch()))
        {
            bf[patchi].evaluate(commsType);
        }
    }
}

} // End namespace Foam

#endif
