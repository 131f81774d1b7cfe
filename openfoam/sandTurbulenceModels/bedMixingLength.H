/*---------------------------------------------------------------------------*\
    sandTurbulenceModels -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Class
    Foam::RASModels::bedMixingLength

Description
    Prandtl's mixing length over a mobile grain bed, the closure of the
    aeolian DEM literature: nu_t = l^2 |S|, |S| = sqrt(2 S:S) (= |dU/dy| in a
    shear flow), with the length l integrated up each column of cells from the
    bottom of the domain, so that the bed's roughness and the origin of the log
    law emerge from the grains (no wall function, no z0 input). Two forms:
      solidFraction (Li & Sawamoto 1995):
          l = kappa integral_0^y max(0, 1 - phi/phiMax) dy',  phi = 1 - alpha
      airVelocity (Duran, Andreotti & Claudin 2012, Phys. Fluids 24, 103306):
          dl/dy = kappa (1 - exp(-sqrt(|U| l / (Rc nu)))),  l(0) = 0, Rc = 7
    The column structure is built once from the mesh (bedColumns).

    The gas fraction is sandFoam's registered field alpha. Under a solver that
    has none (a stock one, which loads the model from libsandTurbulenceModels)
    the solidFraction form takes clear air, alpha = 1, and says so once in the
    log: l = kappa y, Prandtl's length over a smooth wall.

    k and epsilon are not solved; for the exchange and the statistics they are
    the local-equilibrium values of the shear: k = nu_t |S| / sqrt(Cmu),
    epsilon = nu_t |S|^2. The length is written as the field mixingLength.

    Coefficients (RAS dictionary bedMixingLengthCoeffs): form, kappa, phiMax,
    Rc, Cmu.
\*---------------------------------------------------------------------------*/

#ifndef bedMixingLength_H
#define bedMixingLength_H

#include "RASModel.H"
#include "eddyViscosity.H"
#include "bedColumns.H"

namespace Foam
{
namespace RASModels
{

template<class BasicTurbulenceModel>
class bedMixingLength
:
    public eddyViscosity<RASModel<BasicTurbulenceModel>>
{
    // Private data

        word form_;
        scalar kappa_;
        scalar phiMax_;
        scalar Rc_;
        scalar Cmu_;

        bedColumns columns_;

        //- The clear-air default of a solver without alpha was announced
        bool warnedClearAir_;

        volScalarField mixingLength_;

    // Private member functions

        tmp<volScalarField> magS() const;

        bedMixingLength(const bedMixingLength&) = delete;
        void operator=(const bedMixingLength&) = delete;

protected:

        virtual void correctNut();

public:

    typedef typename BasicTurbulenceModel::alphaField alphaField;
    typedef typename BasicTurbulenceModel::rhoField rhoField;
    typedef typename BasicTurbulenceModel::transportModel transportModel;

    TypeName("bedMixingLength");

    bedMixingLength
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

    virtual ~bedMixingLength() = default;

    virtual bool read();

    virtual tmp<volScalarField> k() const;

    virtual tmp<volScalarField> epsilon() const;

    virtual void correct();
};

} // End namespace RASModels
} // End namespace Foam

#ifdef NoRepository
    #include "bedMixingLength.C"
#endif

#endif
