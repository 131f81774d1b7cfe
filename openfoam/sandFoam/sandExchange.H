/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

    sandExchange: the binary file protocol between sandFoam and the coupler.
    Plain C++11 + POSIX; no OpenFOAM types, so it can be read on its own.
    The protocol is documented in docs/exchange-protocol.md.

    Every file is one record:
        64-byte little-endian header
            char[8]  magic "SANDXCH\0"
            uint32   version (1)
            uint32   kind (1 mesh, 2 to_gas, 3 from_gas)
            int64    step index
            uint64   nrows (cells)
            uint64   ncols (values per cell)
            uint32   dtype (1 = float64 little-endian)
            uint32   flags
            float64  simulation time of the record
            uint64   payload bytes (= nrows*ncols*8)
        payload: nrows*ncols float64, row-major (all values of cell 0 first)
    Written under a temporary name and renamed into place, so a reader never
    sees a partial file.
\*---------------------------------------------------------------------------*/

#ifndef sandExchange_H
#define sandExchange_H

#include <cstdint>
#include <string>
#include <vector>

namespace sandExchange
{

static const char magic[8] = {'S', 'A', 'N', 'D', 'X', 'C', 'H', '\0'};
static const std::uint32_t protocolVersion = 1;

enum Kind : std::uint32_t
{
    kindMesh = 1,
    kindToGas = 2,
    kindFromGas = 3
};

static const std::uint32_t dtypeFloat64LE = 1;

// Columns of the three kinds of records
static const std::uint64_t meshCols = 4;     // Cx Cy Cz V
static const std::uint64_t toGasCols = 5;    // alpha Ksl Sx Sy Sz
static const std::uint64_t fromGasCols = 7;  // Ux Uy Uz p nuEff k epsilon

// flags of a from_gas record
static const std::uint32_t flagTurbulent = 1;

struct Header
{
    char magic[8];
    std::uint32_t version;
    std::uint32_t kind;
    std::int64_t step;
    std::uint64_t nrows;
    std::uint64_t ncols;
    std::uint32_t dtype;
    std::uint32_t flags;
    double time;
    std::uint64_t payloadBytes;
};

static_assert(sizeof(Header) == 64, "exchange header must be 64 bytes");

//- True on a little-endian host (the only one supported)
bool hostIsLittleEndian();

//- Name of the record of a step: <prefix>.<step, 9 digits>.bin
std::string stepFileName(const std::string& prefix, long long step);

//- Write a record atomically (temporary name in the same directory, then
//  rename). Returns an empty string on success, else a description.
std::string writeRecord
(
    const std::string& path,
    std::uint32_t kind,
    long long step,
    double time,
    std::uint32_t flags,
    const std::vector<double>& data,
    std::uint64_t nrows,
    std::uint64_t ncols
);

//- Read and check a record: magic, version, kind, step, shape, size and
//  finiteness. Returns an empty string on success, else a description.
std::string readRecord
(
    const std::string& path,
    std::uint32_t kind,
    long long step,
    std::uint64_t nrows,
    std::uint64_t ncols,
    std::vector<double>& data,
    double& time
);

enum WaitResult
{
    waitReady,      // the file exists
    waitStop,       // the stop file exists
    waitTimeout,    // nothing within the time-out
    waitPeerGone    // the coupler process no longer exists
};

//- One end of a doorbell: a named pipe the writer rings (8 bytes: its
//  CLOCK_MONOTONIC time) after a record is renamed into place, and the reader
//  blocks on with poll(). Opened read-write and non-blocking, so opening never
//  waits for the other end and the reader never sees end-of-file. A ring only
//  says "look now": the record files stay the truth.
class Doorbell
{
    int fd_;
    long wakes_;
    double latencySum_;
    double latencyMax_;

public:
    Doorbell();
    ~Doorbell();
    Doorbell(const Doorbell&) = delete;
    Doorbell& operator=(const Doorbell&) = delete;

    //- Open the bell at path if it is a named pipe; false (poll instead) if not
    bool open(const std::string& path);
    bool isOpen() const { return fd_ >= 0; }
    void ring() const;
    //- Empty the pipe; the latest ring's time, NaN if there was none
    double drain() const;
    //- Block up to timeoutSeconds for a ring; its time, NaN if none came
    double wait(double timeoutSeconds) const;
    //- Count one wake-up that found the record rung at rungAt
    void woke(double rungAt);
    long wakes() const { return wakes_; }
    double latencyMean() const;
    double latencyMax() const { return latencyMax_; }
};

//- How a wait passes the time between two looks
enum class Pause
{
    doorbell,   //!< block on the reader's bell, at most 50 ms at a time
    poll        //!< sleep, 5 us doubling up to 0.2 ms
};

//- Wait for the record at path, or the stop file, with the peer (pid > 0)
//  alive, at most timeoutSeconds. What it looks at on every wake-up, and in
//  which order, is the protocol's "wait loop" (docs/exchange-protocol.md).
//  Between wake-ups it pauses as told; Pause::doorbell on a bell that is not
//  open polls.
WaitResult waitForFile
(
    const std::string& path,
    const std::string& stopPath,
    double timeoutSeconds,
    long peerPid,
    Pause pause,
    Doorbell& bell
);

//- True if the process exists and is not a zombie
bool processAlive(long pid);

bool fileExists(const std::string& path);

//- Wall-clock seconds (monotonic)
double now();

//- CPU seconds of this process
double cpuNow();

} // namespace sandExchange

#endif
