// Pressure equation of the volume-averaged system.
//
// From the momentum matrix A U = H - alpha grad p:
//     U = HbyA - rAU alpha grad p,          HbyA = H/A, rAU = 1/A
// and on the faces (superficial flux)
//     alphaPhi = alpha_f phiHbyA - alpha_f (alpha rAU)_f snGrad(p) |Sf|
// Continuity d(alpha)/dt + div(alphaPhi) = 0 then gives
//     laplacian(alpha_f (alpha rAU)_f, p) = div(alpha_f phiHbyA) + d(alpha)/dt
//
// The transient flux correction (ddtCorr) is the density-weighted one with
// alpha in place of rho.

{
    volScalarField rAU(1.0/UEqn.A());
    const surfaceScalarField alphaf(fvc::interpolate(alpha));
    const surfaceScalarField alpharAUf("alpharAUf", fvc::interpolate(alpha*rAU));

    volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));

    surfaceScalarField alphaPhiHbyA
    (
        "alphaPhiHbyA",
        alphaf*fvc::flux(HbyA)
      + alpharAUf*fvc::ddtCorr(alpha, U, alphaPhi)
    );

    if (pimple.nCorrPISO() <= 1)
    {
        tUEqn.clear();
    }

    const surfaceScalarField Dp("Dp", alphaf*alpharAUf);

    // finalInnerIter() is true only inside the last non-orthogonal corrector
    // of the last PISO corrector: remembered for the continuity report below
    bool finalInner = false;

    while (pimple.correctNonOrthogonal())
    {
        finalInner = pimple.finalInnerIter();

        fvScalarMatrix pEqn
        (
            fvm::laplacian(Dp, p) == fvc::div(alphaPhiHbyA) + dAlphadt
        );

        pEqn.setReference(pRefCell, pRefValue);

        pEqn.solve(mesh.solver(p.select(pimple.finalInnerIter())));

        if (pimple.finalNonOrthogonalIter())
        {
            alphaPhi = alphaPhiHbyA - pEqn.flux();
        }
    }

    p.relax();

    U = HbyA - rAU*alpha*fvc::grad(p);
    U.correctBoundaryConditions();

    // interstitial flux for the turbulence model
    phi = alphaPhi/alphaf;

    if (finalInner && logThisStep)
    {
        const volScalarField contErr(dAlphadt + fvc::div(alphaPhi));
        const scalar sumLocal =
            runTime.deltaTValue()*mag(contErr)().weightedAverage(mesh.V()).value();
        Info<< "continuity error: sum local = " << sumLocal << endl;
    }
}
