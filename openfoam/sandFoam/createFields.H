// Fields of sandFoam.
//
//   U      interstitial gas velocity (m/s)
//   p      kinematic pressure p/rho_f (m2/s2); gravity is absorbed in it
//          (-alpha grad p + alpha g = -alpha grad(p - g.x), exactly)
//   alpha  gas volume fraction alpha_f (1)
//   Ksl    implicit drag coefficient beta/rho_f (1/s): momentum sink -Ksl U
//   Sdrag  explicit momentum source per unit mixture volume (m/s2)
//
// alpha, Ksl and Sdrag are read from the start time directory when present
// (standalone mode) and otherwise start at 1, 0, 0; in coupled mode they are
// replaced every fluid step by what the coupler sends.

Info<< "Reading field p\n" << endl;
volScalarField p
(
    IOobject
    (
        "p",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

Info<< "Reading field U\n" << endl;
volVectorField U
(
    IOobject
    (
        "U",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

// v1912's fixedShearStress sets its value to the cell values when it is read; the written
// value (from the last step's stress balance) is put back, so that a restart starts from the
// same boundary gradients as the uninterrupted run (the mixing length's nu_t uses grad U).
// Only for a time the solver wrote itself (t > 0): the value of a case's initial field is a
// placeholder.
if (runTime.value() > 0)
{
    IFstream fieldFile(U.objectPath());
    const dictionary fieldDict(fieldFile);
    const dictionary& bf = fieldDict.subDict("boundaryField");
    forAll(U.boundaryField(), patchi)
    {
        const word& name = mesh.boundary()[patchi].name();
        if
        (
            isA<fixedShearStressFvPatchVectorField>(U.boundaryField()[patchi])
         && bf.found(name)
         && bf.subDict(name).found("value")
        )
        {
            const vectorField written
            (
                "value", bf.subDict(name), U.boundaryField()[patchi].size()
            );
            U.boundaryFieldRef()[patchi] == written;
        }
    }
}

// in parallel: the neighbours' values on the processor patches, whatever decomposePar wrote
evaluateProcessorPatches(p);
evaluateProcessorPatches(U);

volScalarField alpha
(
    IOobject
    (
        "alpha",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedScalar("one", dimless, 1.0),
    zeroGradientFvPatchScalarField::typeName
);
// before its old time is kept: d(alpha)/dt and the flux's ddt correction use it
evaluateProcessorPatches(alpha);
alpha.oldTime();

volScalarField Ksl
(
    IOobject
    (
        "Ksl",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedScalar("zero", dimless/dimTime, 0.0),
    zeroGradientFvPatchScalarField::typeName
);

volVectorField Sdrag
(
    IOobject
    (
        "Sdrag",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedVector("zero", dimVelocity/dimTime, Zero),
    zeroGradientFvPatchVectorField::typeName
);

// Interstitial volumetric flux (U.Sf); the turbulence model and the
// transport model see this one.
#include "createPhi.H"

// Superficial flux (alpha_f U).Sf; the continuity equation holds for it. Written with the
// time directories: recomputed from phi on a restart it would differ by round-off, and a
// restart would not repeat the uninterrupted run.
surfaceScalarField alphaPhi
(
    IOobject
    (
        "alphaPhi",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    fvc::interpolate(alpha)*phi
);

label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p, pimple.dict(), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());

singlePhaseTransportModel laminarTransport(U, phi);

autoPtr<incompressible::turbulenceModel> turbulence
(
    incompressible::turbulenceModel::New(U, phi, laminarTransport)
);
for (const word& name : {"k", "epsilon"})
{
    if (mesh.foundObject<volScalarField>(name))
    {
        evaluateProcessorPatches(mesh.lookupObjectRef<volScalarField>(name));
    }
}

// Effective viscosity nu + nu_t, kept as a field so that it is written with
// the time directories (post-processing computes tau = rho nuEff dU/dy).
volScalarField nuEff
(
    IOobject
    (
        "nuEff",
        runTime.timeName(),
        mesh,
        IOobject::NO_READ,
        IOobject::AUTO_WRITE
    ),
    mesh,
    dimensionedScalar("zero", dimViscosity, 0.0)
);
// (assigned, not constructed from turbulence->nuEff(): that temporary has the
// same name and would keep this field out of the object registry, unwritten)
nuEff = turbulence->nuEff();
