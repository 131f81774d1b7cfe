/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Description
    The per-cell rows of this rank's cells in the records sandFoam writes
    (columns in sandExchange.H): the mesh record (Cx Cy Cz V) and the
    from_gas record (Ux Uy Uz p nuEff k epsilon).
\*---------------------------------------------------------------------------*/

#ifndef exchangeRows_H
#define exchangeRows_H

#include "fvMesh.H"
#include "volFields.H"
#include "sandExchange.H"

#include <vector>

namespace Foam
{

inline void meshRows(const fvMesh& mesh, std::vector<double>& buf)
{
    const volVectorField& C = mesh.C();
    const scalarField& V = mesh.V();
    const std::size_t nc = sandExchange::meshCols;
    buf.resize(std::size_t(mesh.nCells())*nc);
    for (label i = 0; i < mesh.nCells(); ++i)
    {
        double* row = buf.data() + std::size_t(i)*nc;
        row[0] = C[i].x();
        row[1] = C[i].y();
        row[2] = C[i].z();
        row[3] = V[i];
    }
}


inline void fromGasRows
(
    const volVectorField& U,
    const volScalarField& p,
    const volScalarField& nuEff,
    const volScalarField& k,
    const volScalarField& epsilon,
    std::vector<double>& buf
)
{
    const std::size_t nc = sandExchange::fromGasCols;
    buf.resize(std::size_t(U.size())*nc);
    for (label i = 0; i < U.size(); ++i)
    {
        double* row = buf.data() + std::size_t(i)*nc;
        row[0] = U[i].x();
        row[1] = U[i].y();
        row[2] = U[i].z();
        row[3] = p[i];
        row[4] = nuEff[i];
        row[5] = k[i];
        row[6] = epsilon[i];
    }
}

} // End namespace Foam

#endif
