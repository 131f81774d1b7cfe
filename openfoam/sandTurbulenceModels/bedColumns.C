/*---------------------------------------------------------------------------*\
    sandTurbulenceModels -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)
\*---------------------------------------------------------------------------*/

#include "bedColumns.H"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <utility>

namespace
{

//- In a parallel run every column must lie on one rank: the closures integrate
//  up whole columns. The master looks for an x-z position on two ranks.
void checkWholeColumns
(
    const std::map<std::pair<long long, long long>, Foam::label>& index,
    const Foam::boundBox& bb,
    const Foam::scalar tol
)
{
    using namespace Foam;
    if (!Pstream::parRun())
    {
        return;
    }
    List<List<Pair<scalar>>> keys(Pstream::nProcs());
    for (const auto& entry : index)
    {
        keys[Pstream::myProcNo()].append
        (
            Pair<scalar>(scalar(entry.first.first), scalar(entry.first.second))
        );
    }
    Pstream::gatherList(keys);
    string problem;
    if (Pstream::master())
    {
        std::map<std::pair<long long, long long>, label> owner;
        forAll(keys, proci)
        {
            for (const Pair<scalar>& k : keys[proci])
            {
                const std::pair<long long, long long> key
                (
                    std::llround(k.first()), std::llround(k.second())
                );
                const auto found = owner.emplace(key, proci);
                if (!found.second && problem.empty())
                {
                    std::ostringstream os;
                    os  << "the column at x = " << bb.min().x() + k.first()*tol
                        << ", z = " << bb.min().z() + k.second()*tol
                        << " spans processors " << found.first->second
                        << " and " << proci;
                    problem = os.str();
                }
            }
        }
    }
    Pstream::scatter(problem);
    if (!problem.empty())
    {
        FatalErrorInFunction
            << "bedColumns: " << problem.c_str() << ". The bed closures"
            << " integrate up whole columns: decompose along x and z only"
            << " (never y), whole columns per processor" << exit(FatalError);
    }
}

} // namespace

Foam::bedColumns::bedColumns(const fvMesh& mesh)
:
    dy_(mesh.nCells(), 0.0)
{
    const pointField& pts = mesh.points();
    const cellList& cells = mesh.cells();
    const faceList& faces = mesh.faces();
    const vectorField& C = mesh.C().primitiveField();

    const boundBox bb(mesh.bounds());
    const scalar tol = 1e-6*max(bb.span().x(), bb.span().z() + VSMALL);

    // one key per x-z position of the centres, rounded to the tolerance
    std::map<std::pair<long long, long long>, label> index;
    forAll(cells, celli)
    {
        scalar ymin = GREAT, ymax = -GREAT;
        for (const label facei : cells[celli])
        {
            for (const label pointi : faces[facei])
            {
                ymin = min(ymin, pts[pointi].y());
                ymax = max(ymax, pts[pointi].y());
            }
        }
        dy_[celli] = ymax - ymin;

        const std::pair<long long, long long> key
        (
            std::llround((C[celli].x() - bb.min().x())/tol),
            std::llround((C[celli].z() - bb.min().z())/tol)
        );
        auto it = index.find(key);
        if (it == index.end())
        {
            it = index.emplace(key, label(columns_.size())).first;
            columns_.emplace_back();
        }
        columns_[it->second].push_back(celli);
    }
    checkWholeColumns(index, bb, tol);
    for (auto& col : columns_)
    {
        std::sort
        (
            col.begin(), col.end(),
            [&C](label a, label b) { return C[a].y() < C[b].y(); }
        );
    }
    Info<< "bedColumns: " << columns_.size() << " columns of "
        << (columns_.empty() ? 0 : columns_.front().size()) << " cells" << endl;
}


Foam::tmp<Foam::scalarField> Foam::bedColumns::clearLength
(
    const scalarField& alpha,
    const scalar kappa,
    const scalar phiMax
) const
{
    tmp<scalarField> tl(new scalarField(alpha.size(), 0.0));
    scalarField& l = tl.ref();
    for (const auto& col : columns_)
    {
        scalar below = 0;
        for (const label c : col)
        {
            const scalar clear = max(scalar(0), 1 - (1 - alpha[c])/phiMax);
            l[c] = kappa*(below + 0.5*clear*dy_[c]);
            below += clear*dy_[c];
        }
    }
    return tl;
}


Foam::tmp<Foam::scalarField> Foam::bedColumns::velocityLength
(
    const scalarField& magU,
    const scalar nu,
    const scalar kappa,
    const scalar Rc
) const
{
    // ds/dy = kappa (1 - exp(-a s)) / (2 s), a = sqrt(|u|/(Rc nu)), s = sqrt(l);
    // its limit at s = 0 is kappa a / 2, so the length grows from zero.
    auto slope = [kappa](scalar s, scalar a)
    {
        const scalar x = a*s;
        if (x < 1e-6)
        {
            return 0.5*kappa*a*(1 - 0.5*x);
        }
        return kappa*(1 - std::exp(-x))/(2*s);
    };
    const int sub = 4;
    tmp<scalarField> tl(new scalarField(magU.size(), 0.0));
    scalarField& l = tl.ref();
    for (const auto& col : columns_)
    {
        scalar s = 0;
        for (const label c : col)
        {
            const scalar a = std::sqrt(max(magU[c], scalar(0))/(Rc*nu));
            const scalar h = 0.5*dy_[c]/sub;
            for (int half = 0; half < 2; ++half)
            {
                for (int i = 0; i < sub; ++i)
                {
                    // classical fourth-order Runge-Kutta step
                    const scalar k1 = slope(s, a);
                    const scalar k2 = slope(s + 0.5*h*k1, a);
                    const scalar k3 = slope(s + 0.5*h*k2, a);
                    const scalar k4 = slope(s + h*k3, a);
                    s += h*(k1 + 2*k2 + 2*k3 + k4)/6;
                }
                if (half == 0)
                {
                    l[c] = s*s;
                }
            }
        }
    }
    return tl;
}
