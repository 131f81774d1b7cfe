/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

Application
    sandFoam

Description
    Transient incompressible solver of the volume-averaged gas equations of
    unresolved CFD-DEM (PHYSICS.md section 2), PIMPLE/PISO, laminar or RAS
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
    At the end of a coupled run it writes <case>/profile.sandFoam.json: where
    its steps went (waiting, reading, setting the fields, solving, writing).
    The protocol is documented in docs/exchange-protocol.md.

    The turbulence model is the standard single-phase one, solved on the
    interstitial velocity and flux (no particle source terms in k and
    epsilon), as in the seed paper's "standard k-epsilon".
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

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

namespace
{

void fillFromGas
(
    std::vector<double>& buf,
    const Foam::volVectorField& U,
    const Foam::volScalarField& p,
    const Foam::volScalarField& nuEff,
    const Foam::volScalarField& k,
    const Foam::volScalarField& epsilon
)
{
    const Foam::label n = U.size();
    const std::size_t nc = sandExchange::fromGasCols;
    buf.resize(std::size_t(n)*nc);
    for (Foam::label i = 0; i < n; ++i)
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

} // namespace


//- profile.sandFoam.json: where the coupled steps went (the Python side reads it)
static void writeProfile
(
    const std::string& path,
    label steps,
    double tWait,
    double cpuWait,
    double tRead,
    double tSet,
    double tSolve,
    double tTimeDir,
    double tWrite,
    const sandExchange::Doorbell& inbox
)
{
    // written whole or not at all: a full disk leaves no file rather than an empty one
    const std::string tmp = path + ".tmp";
    bool written = false;
    {
        std::ofstream os(tmp.c_str());
        os.precision(9);
        auto phase = [&](const char* name, double wall, double cpu, bool last)
        {
            os  << "  \"" << name << "\": {\"wall_s\": " << wall << ", \"cpu_s\": ";
            if (cpu < 0)
            {
                os  << "null";
            }
            else
            {
                os  << cpu;
            }
            os  << ", \"count\": " << steps << "}" << (last ? "\n" : ",\n");
        };
        os  << "{\"process\": \"sandFoam\", \"fluid_steps\": " << steps
            << ", \"phases\": {\n";
        phase("wait", tWait, cpuWait, false);
        phase("read", tRead, -1, false);
        phase("set_fields", tSet, -1, false);
        phase("solve", tSolve, -1, false);
        phase("time_directory", tTimeDir, -1, false);
        phase("write", tWrite, -1, true);
        os  << "}, \"wake\": {";
        if (inbox.isOpen())
        {
            os  << "\"wakes\": " << inbox.wakes() << ", \"latency_mean_s\": "
                << (inbox.wakes() ? inbox.latencyMean() : 0.0)
                << ", \"latency_max_s\": " << inbox.latencyMax();
        }
        os  << "}}\n";
        os.flush();
        written = bool(os);
    }
    if (!written || std::rename(tmp.c_str(), path.c_str()) != 0)
    {
        std::remove(tmp.c_str());
        Info<< "sandFoam: could not write " << path << " (disk full?)" << endl;
    }
}


int main(int argc, char *argv[])
{
    argList::addNote
    (
        "Volume-averaged incompressible gas solver of the sandstorm CFD-DEM"
        " orchestrator (standalone, or -coupled through exchange files)"
    );
    argList::addBoolOption
    (
        "coupled",
        "exchange alpha, drag and velocity with a coupler every time step"
    );
    argList::addOption
    (
        "exchange",
        "dir",
        "exchange directory of the coupled mode (default: <case>/exchange)"
    );
    argList::addOption
    (
        "couplerPid",
        "pid",
        "coupler process id; exit when it is gone"
        " (default: read <exchange>/coupler.pid if present)"
    );
    argList::addOption
    (
        "timeout",
        "seconds",
        "longest wait for the coupler's input of a step (default 60)"
    );

    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"
    #include "createControl.H"
    #include "createFields.H"

    turbulence->validate();
    nuEff = turbulence->nuEff();

    const bool coupled = args.found("coupled");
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

    // ---------------------------------------------------------------------
    // Coupled-mode set-up
    // ---------------------------------------------------------------------
    fileName exchDir = runTime.globalPath()/"exchange";
    args.readIfPresent("exchange", exchDir);
    exchDir.expand();
    scalar timeout = 60;
    args.readIfPresent("timeout", timeout);
    long couplerPid = 0;

    const label nCells = mesh.nCells();
    const std::string stopPath = exchDir/"stop";
    std::vector<double> buf;
    const bool turbulent =
        word(turbulence->lookup("simulationType")) != "laminar";
    const std::uint32_t outFlags = turbulent ? sandExchange::flagTurbulent : 0u;

    // the master's decision before a step, shared by every rank
    enum { goSolve = 0, goStop = 1, goFail = 2 };
    // global cell order of the exchange (the identity in a serial run)
    std::unique_ptr<globalCells> global;
    std::vector<double> globalBuf;

    // cumulative wall-clock timers (s) of the coupled mode, and the CPU burnt waiting
    double tWait = 0, tRead = 0, tWrite = 0, tSolve = 0, tSet = 0, tTimeDir = 0;
    double cpuWait = 0;
    label nCoupledSteps = 0;
    // the doorbells: this process waits on sandFoam.bell and rings coupler.bell
    // (absent: poll the directory)
    sandExchange::Doorbell inbox;
    sandExchange::Doorbell outbox;

    auto writeFromGas = [&](const label step)
    {
        const double t0 = sandExchange::now();
        const tmp<volScalarField> tk(turbulence->k());
        const tmp<volScalarField> teps(turbulence->epsilon());
        fillFromGas(buf, U, p, nuEff, tk(), teps());
        global->gather(buf, sandExchange::fromGasCols, globalBuf);
        if (Pstream::master())
        {
            // a failed write ends the master; in parallel its exit aborts every rank
            const std::string err = sandExchange::writeRecord
            (
                exchDir/sandExchange::stepFileName("from_gas", step),
                sandExchange::kindFromGas, step, runTime.value(), outFlags,
                globalBuf, std::uint64_t(global->size()),
                sandExchange::fromGasCols
            );
            if (!err.empty())
            {
                FatalErrorInFunction << err << exit(FatalError);
            }
            outbox.ring();
        }
        tWrite += sandExchange::now() - t0;
    };

    if (coupled)
    {
        global.reset(new globalCells(mesh));
        if (!sandExchange::hostIsLittleEndian())
        {
            FatalErrorInFunction
                << "the exchange protocol is little-endian; this host is not"
                << exit(FatalError);
        }
        if (Pstream::master())
        {
            if (!isDir(exchDir))
            {
                mkDir(exchDir);
            }
            if (!args.readIfPresent("couplerPid", couplerPid))
            {
                std::ifstream pidFile((exchDir/"coupler.pid").c_str());
                if (pidFile)
                {
                    pidFile >> couplerPid;
                }
            }
            inbox.open(exchDir/"sandFoam.bell");
            outbox.open(exchDir/"coupler.bell");
        }
        Info<< "Coupled mode: exchange directory " << exchDir
            << ", coupler pid " << couplerPid
            << ", time-out " << timeout << " s, "
            << (inbox.isOpen() && outbox.isOpen() ? "doorbells" : "polling")
            << ", " << global->size() << " cells on " << Pstream::nProcs()
            << " rank(s)" << nl << endl;

        // mesh record: cell centres and volumes
        const volVectorField& C = mesh.C();
        const scalarField& V = mesh.V();
        std::vector<double> meshBuf(std::size_t(nCells)*sandExchange::meshCols);
        for (label i = 0; i < nCells; ++i)
        {
            double* row = meshBuf.data() + std::size_t(i)*sandExchange::meshCols;
            row[0] = C[i].x();
            row[1] = C[i].y();
            row[2] = C[i].z();
            row[3] = V[i];
        }
        // in parallel the master takes the undecomposed mesh's own numbers:
        // exactly the serial record
        if (!Pstream::parRun())
        {
            globalBuf = meshBuf;
        }
        else if (Pstream::master())
        {
            globalCells::serialGeometry(runTime, globalBuf);
            if (globalBuf.size() != std::size_t(global->size())*sandExchange::meshCols)
            {
                FatalErrorInFunction
                    << "the undecomposed mesh of the case has "
                    << globalBuf.size()/sandExchange::meshCols << " cells, the"
                    << " processors " << global->size()
                    << ": decompose the case again" << exit(FatalError);
            }
        }
        if (Pstream::master())
        {
            const std::string err = sandExchange::writeRecord
            (
                exchDir/"mesh.bin", sandExchange::kindMesh, runTime.timeIndex(),
                runTime.value(), 0u, globalBuf, std::uint64_t(global->size()),
                sandExchange::meshCols
            );
            if (!err.empty())
            {
                FatalErrorInFunction << err << exit(FatalError);
            }
        }
        // initial state: the coupler needs U before the first step
        writeFromGas(runTime.timeIndex());
    }

    // * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

    Info<< "\nStarting time loop\n" << endl;

    bool stopRequested = false;
    // A fresh coupled run has no alpha at its start time: its first record must not count as
    // a change of alpha from the default 1. A restart reads alpha of the checkpointed step, and
    // d(alpha)/dt of its first step is then the one the uninterrupted run had.
    bool firstCoupledStep = !isFile(runTime.timePath()/"alpha");

    while (runTime.run())
    {
        const label next = runTime.timeIndex() + 1;
        logThisStep = (next % logInterval == 0);

        if (coupled)
        {
            const std::string inPath =
                exchDir/sandExchange::stepFileName("to_gas", next);
            double t0 = sandExchange::now();
            const double c0 = sandExchange::cpuNow();
            // decision[0]: goSolve, goStop or goFail; decision[1]: the record's time
            double decision[2] = {goSolve, 0};
            std::string why;
            if (Pstream::master())
            {
                const sandExchange::WaitResult res = sandExchange::waitForFile
                (
                    inPath, stopPath, timeout, couplerPid, inbox
                );
                tWait += sandExchange::now() - t0;
                cpuWait += sandExchange::cpuNow() - c0;
                t0 = sandExchange::now();
                std::ostringstream msg;
                if (res == sandExchange::waitStop)
                {
                    decision[0] = goStop;
                }
                else if (res == sandExchange::waitTimeout)
                {
                    msg << "no input from the coupler within " << timeout
                        << " s: waited for " << inPath
                        << ". The coupler is stuck or gone; giving up at time "
                        << runTime.timeName();
                }
                else if (res == sandExchange::waitPeerGone)
                {
                    msg << "the coupler process (pid " << couplerPid
                        << ") is gone while sandFoam waited for " << inPath
                        << "; giving up at time " << runTime.timeName();
                }
                else
                {
                    const std::string err = sandExchange::readRecord
                    (
                        inPath, sandExchange::kindToGas, next,
                        std::uint64_t(global->size()), sandExchange::toGasCols,
                        globalBuf, decision[1]
                    );
                    if (!err.empty())
                    {
                        msg << "bad exchange file: " << err;
                    }
                    for (label i = 0; err.empty() && i < global->size(); ++i)
                    {
                        const double* row = globalBuf.data()
                            + std::size_t(i)*sandExchange::toGasCols;
                        if (!(row[0] > 0 && row[0] <= 1 + 1e-12) || row[1] < 0)
                        {
                            msg.precision(17);
                            msg << inPath << ": cell " << i << " has alpha = "
                                << row[0] << " (must lie in (0, 1]) and Ksl = "
                                << row[1] << " (must be >= 0)";
                            break;
                        }
                    }
                    std::remove(inPath.c_str());
                }
                why = msg.str();
                if (!why.empty())
                {
                    decision[0] = goFail;
                }
            }
            shareFromMaster(decision, 2);
            if (!Pstream::master())
            {
                tWait += sandExchange::now() - t0;
                cpuWait += sandExchange::cpuNow() - c0;
                t0 = sandExchange::now();
            }

            if (decision[0] == goStop)
            {
                Info<< "Stop requested by the coupler (" << stopPath
                    << ") before step " << next << nl << endl;
                stopRequested = true;
                break;
            }
            if (decision[0] == goFail)
            {
                shareFromMaster(why);
                FatalErrorInFunction << why.c_str() << exit(FatalError);
            }
            global->scatter(globalBuf, sandExchange::toGasCols, buf);
            const double inTime = decision[1];
            tRead += sandExchange::now() - t0;

            ++runTime;

            const scalar dt = runTime.deltaTValue();
            if (mag(inTime - runTime.value()) > 1e-3*dt)
            {
                FatalErrorInFunction
                    << inPath << " is for time " << inTime
                    << " but step " << next << " of sandFoam is at time "
                    << runTime.value() << " (deltaT " << dt
                    << "): the coupler's fluid time step differs from"
                    << " controlDict deltaT" << exit(FatalError);
            }

            t0 = sandExchange::now();
            scalarField& a = alpha.primitiveFieldRef();
            scalarField& K = Ksl.primitiveFieldRef();
            vectorField& S = Sdrag.primitiveFieldRef();
            for (label i = 0; i < nCells; ++i)
            {
                const double* row =
                    buf.data() + std::size_t(i)*sandExchange::toGasCols;
                a[i] = row[0];
                K[i] = row[1];
                S[i] = vector(row[2], row[3], row[4]);
            }
            alpha.correctBoundaryConditions();
            Ksl.correctBoundaryConditions();
            Sdrag.correctBoundaryConditions();

            if (firstCoupledStep)
            {
                // no d(alpha)/dt from the defaults to the first real field
                alpha.oldTime() = alpha;
                firstCoupledStep = false;
            }

            dAlphadt = fvc::ddt(alpha);
            if (p.needReference())
            {
                // A closed domain needs a compatible source: the total gas
                // volume cannot change. Remove the (round-off sized, if the
                // coupler conserves particle volume) mean.
                const scalar mean =
                    gSum(dAlphadt.primitiveField()*mesh.V())/gSum(mesh.V());
                dAlphadt.primitiveFieldRef() -= mean;
            }
            tSet += sandExchange::now() - t0;
        }
        else
        {
            ++runTime;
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
            tSolve += sandExchange::now() - tSolve0;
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
        tTimeDir += sandExchange::now() - tDir0;

        if (coupled)
        {
            writeFromGas(runTime.timeIndex());
            ++nCoupledSteps;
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
        Info<< "sandFoam coupled timing: steps " << nCoupledSteps
            << " wait " << tWait << " s read " << tRead
            << " s write " << tWrite << " s solve " << tSolve << " s" << endl;
        if (Pstream::master())
        {
            // the master's timers: it waits for the coupler, the others for it
            writeProfile
            (
                runTime.globalPath()/"profile.sandFoam.json", nCoupledSteps,
                tWait, cpuWait, tRead, tSet, tSolve, tTimeDir, tWrite, inbox
            );
        }
    }

    Info<< "End\n" << endl;

    return 0;
}


// ************************************************************************* //
