/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Application
    sandFoam

Description
    Transient incompressible solver of the volume-averaged gas equations of
    unresolved CFD-DEM (docs/physics.md, the gas), PIMPLE/PISO, laminar or RAS
    turbulence (standard k-epsilon from the v1912 turbulence library), with a
    semi-implicit drag: per cell an implicit coefficient Ksl (1/s, the sink
    -Ksl U is taken with fvm::Sp) plus an explicit source Sdrag (m/s2), and the
    gas volume fraction alpha.

    Two modes.
      standalone (default): alpha, Ksl and Sdrag are read once from the start
        time directory (default 1, 0, 0) and the solver marches to endTime like
        any OpenFOAM solver.
      -coupled: ONE process for the whole coupled run. Before each fluid step
        n it waits (on its doorbell <exchange>/sandFoam.bell, a named pipe the
        coupler rings; polling when there is none) for the coupler's record
        <exchange>/to_gas.<n>.bin (alpha, Ksl, Sdrag per cell), solves the step
        and writes <exchange>/from_gas.<n>.bin (U, p, nuEff, k, epsilon per
        cell). At start it writes <exchange>/mesh.bin (cell centres, volumes)
        and from_gas.<n0>.bin with the initial state, ringing
        <exchange>/coupler.bell after each record. It stops cleanly when
        <exchange>/stop appears, and exits non-zero with a clear message when
        the coupler is gone (its pid from -couplerPid or <exchange>/coupler.pid
        no longer exists) or sends nothing within -timeout seconds.
    Parallel (-parallel, a case decomposed along x and z): the master alone
        waits, reads and writes the exchange, in the global (serial blockMesh)
        cell order; it gathers and scatters the per-cell rows through
        cellProcAddressing (globalCells) and shares every decision (solve,
        stop, fail) with all ranks (masterDecision). The records are those of a
        serial run.
    Time directories are written at the controlDict interval in both modes.
    At the end of a coupled run it writes <case>/timings.sandFoam.json: where
    its steps went (waiting, reading, setting the fields, solving, writing).
    The protocol is documented in docs/exchange-protocol.md.

    The turbulence model is the standard single-phase one, solved on the
    interstitial velocity and flux (no particle source terms in k and
    epsilon), as in the seed paper's "standard k-epsilon", or one of the
    bed-aware closures of libsandTurbulenceModels (openfoam/sandTurbulenceModels,
    linked: twoPhaseKEpsilon, bedMixingLength), which see alpha and Ksl.

    main() reads as its steps; the coupling is in createCoupling.H (set-up,
    mesh.bin, the initial record), receiveToGas.H and setCouplingFields.H
    (before a step) and sendFromGas.H (after it).
\*---------------------------------------------------------------------------*/

#define PIMPLE_CONTROL

#include "fvCFD.H"
#include "singlePhaseTransportModel.H"
#include "turbulentTransportModel.H"
#include "pimpleControl.H"
#include "zeroGradientFvPatchFields.H"
#include "fixedShearStressFvPatchVectorField.H"
#include "IFstream.H"

#include "sandExchange.H"
#include "globalCells.H"
#include "masterDecision.H"
#include "processorPatches.H"
#include "exchangeRows.H"
#include "couplingTimings.H"

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

int main(int argc, char *argv[])
{
    argList::addNote
    (
        "Volume-averaged incompressible gas solver of the sandstorm CFD-DEM"
        " orchestrator (standalone, or -coupled through exchange files)"
    );
    #include "addCouplingOptions.H"

    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"
    #include "createControl.H"
    #include "createFields.H"

    turbulence->validate();
    nuEff = turbulence->nuEff();

    const label logInterval =
        max(label(1), runTime.controlDict().lookupOrDefault<label>("logInterval", 1));
    bool logThisStep = true;

    volScalarField dAlphadt
    (
        IOobject
        (
            "dAlphadt",
            runTime.timeName(),
            mesh,
            IOobject::NO_READ,
            IOobject::NO_WRITE
        ),
        mesh,
        dimensionedScalar("zero", dimless/dimTime, 0.0)
    );

    if (min(alpha).value() <= 0 || max(alpha).value() > 1 + SMALL)
    {
        FatalErrorInFunction
            << "alpha must lie in (0, 1]; found min " << min(alpha).value()
            << ", max " << max(alpha).value() << exit(FatalError);
    }

    #include "createCoupling.H"

    // * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

    Info<< "\nStarting time loop\n" << endl;

    while (runTime.run())
    {
        const label next = runTime.timeIndex() + 1;
        logThisStep = (next % logInterval == 0);

        if (coupled)
        {
            #include "receiveToGas.H"
            if (stopRequested)
            {
                break;
            }
        }

        ++runTime;

        if (coupled)
        {
            #include "setCouplingFields.H"
        }

        if (logThisStep)
        {
            Info<< "Time = " << runTime.timeName() << nl << endl;
        }

        const double tSolve0 = sandExchange::now();

        // Between log steps the per-step output (solver residuals, PIMPLE
        // iterations, and also any warning of that step) is suppressed; a
        // coupled run has 10^5 - 10^6 steps.
        const int infoLevel = messageStream::level;
        if (!logThisStep)
        {
            messageStream::level = 0;
        }

        // --- Pressure-velocity PIMPLE corrector loop
        while (pimple.loop())
        {
            #include "UEqn.H"

            // --- Pressure corrector loop
            while (pimple.correct())
            {
                #include "pEqn.H"
            }

            if (pimple.turbCorr())
            {
                laminarTransport.correct();
                turbulence->correct();
            }
        }

        nuEff = turbulence->nuEff();
        messageStream::level = infoLevel;

        if (coupled)
        {
            timers.solve += sandExchange::now() - tSolve0;
        }

        // The time directory is complete before the coupler hears of this step, so a
        // checkpoint the coupler commits never names a half-written directory. The last
        // step is always written: a run's final checkpoint names it.
        const double tDir0 = sandExchange::now();
        if (runTime.value() > runTime.endTime().value() - 0.5*runTime.deltaTValue())
        {
            runTime.writeNow();
        }
        else
        {
            runTime.write();
        }
        timers.timeDirectory += sandExchange::now() - tDir0;

        if (coupled)
        {
            #include "sendFromGas.H"
            ++timers.steps;
        }

        if (logThisStep)
        {
            runTime.printExecutionTime(Info);
        }
    }

    if (stopRequested && !runTime.writeTime())
    {
        runTime.writeNow();
    }

    if (coupled)
    {
        Info<< "sandFoam coupled timing: steps " << timers.steps
            << " wait " << timers.wait << " s read " << timers.read
            << " s write " << timers.write << " s solve " << timers.solve
            << " s" << endl;
        if (Pstream::master())
        {
            // the master's timers: it waits for the coupler, the others for it
            writeCouplingProfile
            (
                runTime.globalPath()/"timings.sandFoam.json", timers, inbox
            );
        }
    }

    Info<< "End\n" << endl;

    return 0;
}


// ************************************************************************* //
