/*---------------------------------------------------------------------------*\
    sandTurbulenceModels -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)
\*---------------------------------------------------------------------------*/

#include "twoPhaseKEpsilon.H"
#include "fvmSup.H"

namespace Foam
{
namespace RASModels
{

template<class BasicTurbulenceModel>
twoPhaseKEpsilon<BasicTurbulenceModel>::twoPhaseKEpsilon
(
    const alphaField& alpha,
    const rhoField& rho,
    const volVectorField& U,
    const surfaceScalarField& alphaRhoPhi,
    const surfaceScalarField& phi,
    const transportModel& transport,
    const word& propertiesName,
    const word& type
)
:
    kEpsilon<BasicTurbulenceModel>
    (
        alpha, rho, U, alphaRhoPhi, phi, transport, propertiesName, type
    ),
    B_(dimensioned<scalar>::lookupOrAddToDict("B", this->coeffDict_, 0.25)),
    C3eps_
    (
        dimensioned<scalar>::lookupOrAddToDict("C3eps", this->coeffDict_, 1.2)
    ),
    rhoSolid_
    (
        dimensioned<scalar>::lookupOrAddToDict
        (
            "rhoSolid", this->coeffDict_, 2650.0
        )
    ),
    rhoFluid_
    (
        dimensioned<scalar>::lookupOrAddToDict("rhoFluid", this->coeffDict_, 1.2)
    ),
    kappa_(this->coeffDict_.template lookupOrDefault<scalar>("kappa", 0.41)),
    Rc_(this->coeffDict_.template lookupOrDefault<scalar>("Rc", 7.0)),
    columns_(this->mesh_),
    noParticlesNoted_(false)
{
    if (type == typeName)
    {
        this->printCoeffs(type);
    }
}


template<class BasicTurbulenceModel>
tmp<volScalarField::Internal>
twoPhaseKEpsilon<BasicTurbulenceModel>::dampingRate() const
{
    tmp<volScalarField::Internal> trate
    (
        new volScalarField::Internal
        (
            IOobject
            (
                "twoPhaseKEpsilon:dampingRate",
                this->runTime_.timeName(),
                this->mesh_
            ),
            this->mesh_,
            dimensionedScalar(dimless/dimTime, Zero)
        )
    );
    const volScalarField* alphaPtr =
        this->mesh_.template cfindObject<volScalarField>("alpha");
    const volScalarField* KslPtr =
        this->mesh_.template cfindObject<volScalarField>("Ksl");
    if (!alphaPtr || !KslPtr)
    {
        if (!noParticlesNoted_)
        {
            Info<< "twoPhaseKEpsilon: no fields alpha and Ksl (the solver is"
                << " not sandFoam): no particles, no drag damping" << endl;
            noParticlesNoted_ = true;
        }
        return trate;
    }

    const scalarField& alpha = alphaPtr->primitiveField();
    const scalarField& Ksl = KslPtr->primitiveField();
    const scalarField& k = this->k_.primitiveField();
    const scalarField& eps = this->epsilon_.primitiveField();
    const scalar B = B_.value();
    const scalar rs = rhoSolid_.value();
    const scalar rf = rhoFluid_.value();

    scalarField& rate = trate.ref().field();
    forAll(rate, i)
    {
        if (Ksl[i] <= 0)
        {
            continue;
        }
        const scalar alphaS = max(scalar(0), 1 - alpha[i]);
        // St = t_p / t_l = (rho_s alpha_s / (rho_f Ksl)) (6 epsilon / k)
        const scalar St =
            rs*alphaS/(rf*Ksl[i])*6*eps[i]/max(k[i], this->kMin_.value());
        const scalar tmf = std::exp(-B*St);
        rate[i] = 2*Ksl[i]*(1 - tmf)/alpha[i];
    }
    return trate;
}


template<class BasicTurbulenceModel>
tmp<fvScalarMatrix> twoPhaseKEpsilon<BasicTurbulenceModel>::kSource() const
{
    return -fvm::Sp(dampingRate(), this->k_);
}


template<class BasicTurbulenceModel>
tmp<fvScalarMatrix>
twoPhaseKEpsilon<BasicTurbulenceModel>::epsilonSource() const
{
    return -fvm::Sp(C3eps_*dampingRate(), this->epsilon_);
}


template<class BasicTurbulenceModel>
void twoPhaseKEpsilon<BasicTurbulenceModel>::correctNut()
{
    const scalar Cmu = this->Cmu_.value();
    const scalar nu = gAverage(this->nu()().primitiveField());
    const scalarField lb
    (
        columns_.velocityLength
        (
            mag(this->U_.primitiveField()), nu, kappa_, Rc_
        )
    );
    const scalarField& k = this->k_.primitiveField();
    const scalarField& eps = this->epsilon_.primitiveField();
    scalarField& nut = this->nut_.primitiveFieldRef();
    const scalar cmu4 = std::pow(Cmu, 0.25);
    forAll(nut, i)
    {
        nut[i] = min
        (
            Cmu*sqr(k[i])/max(eps[i], this->epsilonMin_.value()),
            cmu4*std::sqrt(k[i])*lb[i]
        );
    }
    this->nut_.correctBoundaryConditions();
    fv::options::New(this->mesh_).correct(this->nut_);

    BasicTurbulenceModel::correctNut();
}


template<class BasicTurbulenceModel>
bool twoPhaseKEpsilon<BasicTurbulenceModel>::read()
{
    if (kEpsilon<BasicTurbulenceModel>::read())
    {
        B_.readIfPresent(this->coeffDict());
        C3eps_.readIfPresent(this->coeffDict());
        rhoSolid_.readIfPresent(this->coeffDict());
        rhoFluid_.readIfPresent(this->coeffDict());
        this->coeffDict().readIfPresent("kappa", kappa_);
        this->coeffDict().readIfPresent("Rc", Rc_);
        return true;
    }
    return false;
}

} // End namespace RASModels
} // End namespace Foam
