/*---------------------------------------------------------------------------*\
    sandTurbulenceModels -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Class
    Foam::bedColumns

Description
    The cells of the mesh as vertical columns (y up): one column per x-z
    position of the cell centres, its cells ordered from the bottom, with each
    cell's height (the y extent of its points). Built once from the mesh; the
    bed-aware closures integrate a length up each column every time step.
    Serial, or decomposed along x and z only (a column never spans ranks).
\*---------------------------------------------------------------------------*/

#ifndef bedColumns_H
#define bedColumns_H

#include "fvMesh.H"
#include "volFields.H"
#include <vector>

namespace Foam
{

class bedColumns
{
    //- cells of each column, bottom first
    std::vector<std::vector<label>> columns_;

    //- y extent of each cell (m)
    scalarField dy_;

public:

    explicit bedColumns(const fvMesh& mesh);

    const std::vector<std::vector<label>>& columns() const
    {
        return columns_;
    }

    const scalarField& dy() const
    {
        return dy_;
    }

    //- kappa times the clear height below each cell centre: the integral of
    //  max(0, 1 - phi/phiMax) dy from the bottom, phi = 1 - alpha (m)
    tmp<scalarField> clearLength
    (
        const scalarField& alpha,
        scalar kappa,
        scalar phiMax
    ) const;

    //- The mixing length of Duran, Andreotti & Claudin (2012) at the cell
    //  centres: dl/dy = kappa (1 - exp(-sqrt(|u| l / (Rc nu)))), l(0) = 0,
    //  integrated for s = sqrt(l) (finite slope at l = 0) (m)
    tmp<scalarField> velocityLength
    (
        const scalarField& magU,
        scalar nu,
        scalar kappa,
        scalar Rc
    ) const;
};

} // End namespace Foam

#endif
