/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Class
    Foam::globalCells

Description
    The cells of a decomposed case in the GLOBAL order (the serial blockMesh
    order of the exchange records). Each rank reads its
    constant/polyMesh/cellProcAddressing (written by decomposePar); the master
    gathers them once and then assembles and splits the per-cell rows of the
    exchange: gather() brings every rank's rows to their global places on the
    master, scatter() sends each rank the rows of its cells. The rows travel as
    raw float64 (exact). Serial: the identity, no communication.
    serialGeometry() gives the master the centres and volumes of the
    undecomposed mesh: a processor mesh sums a cell's faces in another order
    (its processor faces come last, some flipped) and would differ from the
    serial record by round-off.
\*---------------------------------------------------------------------------*/

#ifndef globalCells_H
#define globalCells_H

#include "fvMesh.H"
#include <vector>

namespace Foam
{

class globalCells
{
    label nLocal_;
    label nGlobal_;

    //- master: the global index of each cell of every rank
    List<labelList> procCells_;

public:

    explicit globalCells(const fvMesh& mesh);

    //- cells of the whole (undecomposed) mesh
    label size() const
    {
        return nGlobal_;
    }

    //- master: global rows (nGlobal x ncols) from every rank's local rows;
    //  other ranks: send theirs (global is left untouched)
    void gather
    (
        const std::vector<double>& local,
        std::size_t ncols,
        std::vector<double>& global
    ) const;

    //- master: rows Cx Cy Cz V of the undecomposed mesh of the case, as a
    //  serial run computes them (read from <case>/constant/polyMesh)
    static void serialGeometry(const Time& runTime, std::vector<double>& rows);

    //- every rank: its local rows (nLocal x ncols) of the master's global rows
    void scatter
    (
        const std::vector<double>& global,
        std::size_t ncols,
        std::vector<double>& local
    ) const;
};

} // End namespace Foam

#endif
