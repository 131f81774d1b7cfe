/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)
\*---------------------------------------------------------------------------*/

#include "globalCells.H"
#include "labelIOList.H"
#include "IPstream.H"
#include "OPstream.H"
#include "polyMesh.H"

namespace
{

// a tag of its own: the rows never mix with OpenFOAM's messages
const int rowsTag = 30517;

} // namespace


Foam::globalCells::globalCells(const fvMesh& mesh)
:
    nLocal_(mesh.nCells()),
    nGlobal_(mesh.nCells()),
    procCells_()
{
    if (!Pstream::parRun())
    {
        return;
    }
    const labelIOList addressing
    (
        IOobject
        (
            "cellProcAddressing",
            mesh.facesInstance(),
            polyMesh::meshSubDir,
            mesh,
            IOobject::MUST_READ,
            IOobject::NO_WRITE,
            false
        )
    );
    if (addressing.size() != nLocal_)
    {
        FatalErrorInFunction
            << "cellProcAddressing has " << addressing.size()
            << " entries for " << nLocal_ << " cells" << exit(FatalError);
    }
    nGlobal_ = returnReduce(nLocal_, sumOp<label>());

    procCells_.setSize(Pstream::nProcs());
    procCells_[Pstream::myProcNo()] = addressing;
    Pstream::gatherList(procCells_);

    // the master checks that the ranks' cells are the global cells, each once
    bool ok = true;
    if (Pstream::master())
    {
        labelList seen(nGlobal_, 0);
        for (const labelList& cells : procCells_)
        {
            for (const label c : cells)
            {
                if (c < 0 || c >= nGlobal_ || seen[c]++)
                {
                    ok = false;
                }
            }
        }
    }
    Pstream::scatter(ok);
    if (!ok)
    {
        FatalErrorInFunction
            << "the cellProcAddressing of the processors is not a permutation"
            << " of the " << nGlobal_ << " cells: decompose the case again"
            << exit(FatalError);
    }
}


void Foam::globalCells::gather
(
    const std::vector<double>& local,
    const std::size_t ncols,
    std::vector<double>& global
) const
{
    if (!Pstream::parRun())
    {
        global = local;
        return;
    }
    const auto commsType = UPstream::commsTypes::scheduled;
    if (!Pstream::master())
    {
        UOPstream::write
        (
            commsType, Pstream::masterNo(),
            reinterpret_cast<const char*>(local.data()),
            std::streamsize(local.size()*sizeof(double)), rowsTag
        );
        return;
    }
    global.resize(std::size_t(nGlobal_)*ncols);
    std::vector<double> rows;
    forAll(procCells_, proci)
    {
        const labelList& cells = procCells_[proci];
        const std::vector<double>* src = &local;
        if (proci != Pstream::myProcNo())
        {
            rows.resize(std::size_t(cells.size())*ncols);
            UIPstream::read
            (
                commsType, proci, reinterpret_cast<char*>(rows.data()),
                std::streamsize(rows.size()*sizeof(double)), rowsTag
            );
            src = &rows;
        }
        forAll(cells, i)
        {
            const double* from = src->data() + std::size_t(i)*ncols;
            double* to = global.data() + std::size_t(cells[i])*ncols;
            std::copy(from, from + ncols, to);
        }
    }
}


void Foam::globalCells::scatter
(
    const std::vector<double>& global,
    const std::size_t ncols,
    std::vector<double>& local
) const
{
    if (!Pstream::parRun())
    {
        local = global;
        return;
    }
    const auto commsType = UPstream::commsTypes::scheduled;
    local.resize(std::size_t(nLocal_)*ncols);
    if (!Pstream::master())
    {
        UIPstream::read
        (
            commsType, Pstream::masterNo(),
            reinterpret_cast<char*>(local.data()),
            std::streamsize(local.size()*sizeof(double)), rowsTag
        );
        return;
    }
    std::vector<double> rows;
    forAll(procCells_, proci)
    {
        const labelList& cells = procCells_[proci];
        std::vector<double>& dst = proci == Pstream::myProcNo() ? local : rows;
        dst.resize(std::size_t(cells.size())*ncols);
        forAll(cells, i)
        {
            const double* from = global.data() + std::size_t(cells[i])*ncols;
            std::copy(from, from + ncols, dst.data() + std::size_t(i)*ncols);
        }
        if (proci != Pstream::myProcNo())
        {
            UOPstream::write
            (
                commsType, proci, reinterpret_cast<const char*>(rows.data()),
                std::streamsize(rows.size()*sizeof(double)), rowsTag
            );
        }
    }
}


void Foam::globalCells::serialGeometry
(
    const Time& runTime,
    std::vector<double>& rows
)
{
    // the master alone reads the case's own mesh: communication off meanwhile
    const bool parRun = Pstream::parRun();
    Pstream::parRun() = false;
    {
        Time serialTime
        (
            Time::controlDictName,
            runTime.rootPath(),
            runTime.globalCaseName(),
            "system",
            "constant",
            false,
            false
        );
        const polyMesh serial
        (
            IOobject
            (
                polyMesh::defaultRegion,
                serialTime.timeName(),
                serialTime,
                IOobject::MUST_READ
            )
        );
        const vectorField& C = serial.cellCentres();
        const scalarField& V = serial.cellVolumes();
        rows.resize(std::size_t(serial.nCells())*4);
        forAll(C, i)
        {
            double* row = rows.data() + std::size_t(i)*4;
            row[0] = C[i].x();
            row[1] = C[i].y();
            row[2] = C[i].z();
            row[3] = V[i];
        }
    }
    Pstream::parRun() = parRun;
}
