/*---------------------------------------------------------------------------*\
    sandTurbulenceModels -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)
\*---------------------------------------------------------------------------*/

#include "bedMixingLength.H"
#include "fvc.H"
#include "zeroGradientFvPatchFields.H"

namespace Foam
{
namespace RASModels
{

template<class BasicTurbulenceModel>
bedMixingLength<BasicTurbulenceModel>::bedMixingLength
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
    eddyViscosity<RASModel<BasicTurbulenceModel>>
    (
        type, alpha, rho, U, alphaRhoPhi, phi, transport, propertiesName
    ),
    form_(this->coeffDict_.template lookupOrDefault<word>("form", "solidFraction")),
    kappa_(this->coeffDict_.template lookupOrDefault<scalar>("kappa", 0.41)),
    phiMax_(this->coeffDict_.template lookupOrDefault<scalar>("phiMax", 0.55)),
    Rc_(this->coeffDict_.template lookupOrDefault<scalar>("Rc", 7.0)),
    Cmu_(this->coeffDict_.template lookupOrDefault<scalar>("Cmu", 0.09)),
    columns_(this->mesh_),
    warnedClearAir_(false),
    mixingLength_
    (
        IOobject
        (
            "mixingLength",
            this->runTime_.timeName(),
            this->mesh_,
            IOobject::NO_READ,
            IOobject::AUTO_WRITE
        ),
        this->mesh_,
        dimensionedScalar(dimLength, Zero),
        zeroGradientFvPatchScalarField::typeName
    )
{
    if (form_ != "solidFraction" && form_ != "airVelocity")
    {
        FatalIOErrorInFunction(this->coeffDict_)
            << "bedMixingLength: form " << form_
            << " is not one of solidFraction, airVelocity" << exit(FatalIOError);
    }
    if (type == typeName)
    {
        this->printCoeffs(type);
    }
}


template<class BasicTurbulenceModel>
tmp<volScalarField> bedMixingLength<BasicTurbulenceModel>::magS() const
{
    return sqrt(2.0)*mag(symm(fvc::grad(this->U_)));
}


template<class BasicTurbulenceModel>
void bedMixingLength<BasicTurbulenceModel>::correctNut()
{
    scalarField& l = mixingLength_.primitiveFieldRef();
    if (form_ == "solidFraction")
    {
        const volScalarField* alpha =
            this->mesh_.template cfindObject<volScalarField>("alpha");
        if (alpha)
        {
            l = columns_.clearLength(alpha->primitiveField(), kappa_, phiMax_);
        }
        else
        {
            if (!warnedClearAir_)
            {
                Info<< "bedMixingLength: no gas fraction field alpha (the"
                    << " solver is not sandFoam): clear air, alpha = 1" << endl;
                warnedClearAir_ = true;
            }
            l = columns_.clearLength
            (
                scalarField(this->mesh_.nCells(), 1.0), kappa_, phiMax_
            );
        }
    }
    else
    {
        const scalar nu = gAverage(this->nu()().primitiveField());
        l = columns_.velocityLength
        (
            mag(this->U_.primitiveField()), nu, kappa_, Rc_
        );
    }
    mixingLength_.correctBoundaryConditions();

    const tmp<volScalarField> tS(magS());
    this->nut_.primitiveFieldRef() = sqr(l)*tS().primitiveField();
    this->nut_.correctBoundaryConditions();

    BasicTurbulenceModel::correctNut();
}


template<class BasicTurbulenceModel>
tmp<volScalarField> bedMixingLength<BasicTurbulenceModel>::k() const
{
    return tmp<volScalarField>
    (
        new volScalarField
        (
            IOobject
            (
                IOobject::groupName("k", this->alphaRhoPhi_.group()),
                this->runTime_.timeName(),
                this->mesh_
            ),
            this->nut_*magS()/std::sqrt(Cmu_)
        )
    );
}


template<class BasicTurbulenceModel>
tmp<volScalarField> bedMixingLength<BasicTurbulenceModel>::epsilon() const
{
    return tmp<volScalarField>
    (
        new volScalarField
        (
            IOobject
            (
                IOobject::groupName("epsilon", this->alphaRhoPhi_.group()),
                this->runTime_.timeName(),
                this->mesh_
            ),
            this->nut_*sqr(magS())
        )
    );
}


template<class BasicTurbulenceModel>
void bedMixingLength<BasicTurbulenceModel>::correct()
{
    if (!this->turbulence_)
    {
        return;
    }
    eddyViscosity<RASModel<BasicTurbulenceModel>>::correct();
    correctNut();
}


template<class BasicTurbulenceModel>
bool bedMixingLength<BasicTurbulenceModel>::read()
{
    if (eddyViscosity<RASModel<BasicTurbulenceModel>>::read())
    {
        this->coeffDict().readIfPresent("form", form_);
        this->coeffDict().readIfPresent("kappa", kappa_);
        this->coeffDict().readIfPresent("phiMax", phiMax_);
        this->coeffDict().readIfPresent("Rc", Rc_);
        this->coeffDict().readIfPresent("Cmu", Cmu_);
        return true;
    }
    return false;
}

} // End namespace RASModels
} // End namespace Foam
