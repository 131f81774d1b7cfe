// The coupled mode (-coupled): the exchange directory and its doorbells, the
// global cell order of the records, the timers; then mesh.bin and the initial
// from_gas record. Standalone runs declare the same variables and do nothing.

const bool coupled = args.found("coupled");

fileName exchDir = runTime.globalPath()/"exchange";
args.readIfPresent("exchange", exchDir);
exchDir.expand();
scalar timeout = 60;
args.readIfPresent("timeout", timeout);
long couplerPid = 0;

const label nCells = mesh.nCells();
const std::string stopPath = exchDir/"stop";

// this rank's rows, and the master's rows of every cell in the global order
std::vector<double> buf;
std::vector<double> globalBuf;
// the global cell order of the exchange (the identity in a serial run)
std::unique_ptr<globalCells> global;

const bool turbulent =
    word(turbulence->lookup("simulationType")) != "laminar";
const std::uint32_t outFlags = turbulent ? sandExchange::flagTurbulent : 0u;

// the master's decision before a step, shared by every rank
enum { goSolve = 0, goStop = 1, goFail = 2 };

couplingTimes timers;

// the doorbells: this process waits on sandFoam.bell and rings coupler.bell
// (absent: poll the directory)
sandExchange::Doorbell inbox;
sandExchange::Doorbell outbox;

// the to_gas record of the step being solved, and its time
std::string inPath;
double inTime = 0;

bool stopRequested = false;

// A fresh coupled run has no alpha at its start time: its first record must not count as
// a change of alpha from the default 1. A restart reads alpha of the checkpointed step, and
// d(alpha)/dt of its first step is then the one the uninterrupted run had.
bool firstCoupledStep = !isFile(runTime.timePath()/"alpha");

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

    // mesh record: cell centres and volumes. In parallel the master takes the
    // undecomposed mesh's own numbers: exactly the serial record.
    if (!Pstream::parRun())
    {
        meshRows(mesh, globalBuf);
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

    // the initial state: the coupler needs U before the first step
    #include "sendFromGas.H"
}
