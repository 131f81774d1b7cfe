/*---------------------------------------------------------------------------*\
    sandTurbulenceModels -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Class
    Foam::RASModels::twoPhaseKEpsilon

Description
    The standard k-epsilon with the particles' drag damping of k and epsilon
    (the two-phase k-epsilon of SedFoam: Chauchat et al. 2017, Geosci. Model
    Dev. 10, 4367, their eqs. 20-21) and a length-scale limiter at the bed.

    With the coupler's implicit drag coefficient Ksl (1/s, per unit mixture
    volume over rho_f) and the gas fraction alpha, SedFoam's drag coefficient
    is K = rho_f Ksl / (alpha_s alpha) and its sinks become
        k:        -2 Ksl (1 - t_mf) / alpha  k
        epsilon:  -C3eps 2 Ksl (1 - t_mf) / alpha  epsilon
        t_mf = exp(-B St),  St = t_p / t_l,
        t_p = rho_s/(alpha K) = rho_s alpha_s / (rho_f Ksl),  t_l = k / (6 epsilon)
    both taken implicitly (fvm::Sp). B = 0.25 and C3eps = 1.2 are SedFoam's.

    Length-scale limiter: damping alone leaves the k-epsilon length, and so
    nu_t, far too large just above the bed on grids of a few grain diameters
    (measured in this project: 25 x kappa u* h). The eddy viscosity is capped
    at the value of the mixing length grown from the bed:
        nu_t = min(Cmu k^2/epsilon, Cmu^(1/4) sqrt(k) l_b)
    with l_b the length of Duran, Andreotti & Claudin (2012),
    dl/dy = kappa (1 - exp(-sqrt(|U| l/(Rc nu)))) from the bottom (bedColumns):
    it cannot grow where the drag stops the air, so l_b -> kappa (y - y_bed)
    above a bed and inside it stays near zero. This is the limiter
    l <= kappa (y - y_bed) of near-wall length-scale corrections, with the
    bed's surface found by the air itself; in a log layer
    Cmu^(1/4) sqrt(k) = u* and the cap is the log law's kappa u* (y - y_bed).

    The particles enter through sandFoam's registered fields alpha and Ksl.
    Under a solver without them (a stock one, which loads the model from
    libsandTurbulenceModels) there are no particles: no damping (the standard
    k-epsilon with the limiter), said once in the log.

    Coefficients (RAS dictionary twoPhaseKEpsilonCoeffs): those of kEpsilon
    and B, C3eps, rhoSolid, rhoFluid, kappa, Rc.
\*---------------------------------------------------------------------------*/

#ifndef twoPhaseKEpsilon_H
#define twoPhaseKEpsilon_H

#include "kEpsilon.H"
#include "bedColumns.H"

namespace Foam
{
namespace RASModels
{

template<class BasicTurbulenceModel>
class twoPhaseKEpsilon
:
    public kEpsilon<BasicTurbulenceModel>
{
    // Private data

        dimensionedScalar B_;
        dimensionedScalar C3eps_;
        dimensionedScalar rhoSolid_;
        dimensionedScalar rhoFluid_;
        scalar kappa_;
        scalar Rc_;

        bedColumns columns_;

        //- The no-particle default of a solver without alpha and Ksl was announced
        mutable bool noParticlesNoted_;

    // Private member functions

        //- The damping rate 2 Ksl (1 - t_mf) / alpha (1/s)
        tmp<volScalarField::Internal> dampingRate() const;

        twoPhaseKEpsilon(const twoPhaseKEpsilon&) = delete;
        void operator=(const twoPhaseKEpsilon&) = delete;

protected:

        virtual void correctNut();
        virtual tmp<fvScalarMatrix> kSource() const;
        virtual tmp<fvScalarMatrix> epsilonSource() const;

public:

    typedef typename BasicTurbulenceModel::alphaField alphaField;
    typedef typename BasicTurbulenceModel::rhoField rhoField;
    typedef typename BasicTurbulenceModel::transportModel transportModel;

    TypeName("twoPhaseKEpsilon");

    twoPhaseKEpsilon
    (
        const alphaField& alpha,
        const rhoField& rho,
        const volVectorField& U,
        const surfaceScalarField& alphaRhoPhi,
        const surfaceScalarField& phi,
        const transportModel& transport,
        const word& propertiesName = turbulenceModel::propertiesName,
        const word& type = typeName
    );

    virtual ~twoPhaseKEpsilon() = default;

    virtual bool read();
};

} // End namespace RASModels
} // End namespace Foam

#ifdef NoRepository
    #include "twoPhaseKEpsilon.C"
#endif

#endif
