/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)

    Implementation of the exchange records (see sandExchange.H).
\*---------------------------------------------------------------------------*/

#include "sandExchange.H"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

#include <fcntl.h>
#include <limits>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

namespace sandExchange
{

bool hostIsLittleEndian()
{
    const std::uint32_t one = 1;
    unsigned char first;
    std::memcpy(&first, &one, 1);
    return first == 1;
}


std::string stepFileName(const std::string& prefix, long long step)
{
    char buf[64];
    std::snprintf(buf, sizeof(buf), ".%09lld.bin", step);
    return prefix + buf;
}


double now()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return double(ts.tv_sec) + 1e-9*double(ts.tv_nsec);
}


double cpuNow()
{
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9*double(ts.tv_nsec);
}


Doorbell::Doorbell()
:
    fd_(-1),
    wakes_(0),
    latencySum_(0),
    latencyMax_(0)
{}


Doorbell::~Doorbell()
{
    if (fd_ >= 0)
    {
        ::close(fd_);
    }
}


bool Doorbell::open(const std::string& path)
{
    struct stat st;
    if (::stat(path.c_str(), &st) != 0 || !S_ISFIFO(st.st_mode))
    {
        return false;
    }
    fd_ = ::open(path.c_str(), O_RDWR | O_NONBLOCK);
    return fd_ >= 0;
}


void Doorbell::ring() const
{
    if (fd_ < 0)
    {
        return;
    }
    const double t = now();
    // a full pipe (a reader far behind) drops the ring: the record is there anyway
    const ssize_t n = ::write(fd_, &t, sizeof(t));
    (void)n;
}


double Doorbell::drain() const
{
    double latest = std::numeric_limits<double>::quiet_NaN();
    char chunk[512*sizeof(double)];
    for (;;)
    {
        const ssize_t n = ::read(fd_, chunk, sizeof(chunk));
        if (n < ssize_t(sizeof(double)))
        {
            return latest;
        }
        // rings are atomic 8-byte writes: the last 8 bytes are the latest
        std::memcpy(&latest, chunk + n - sizeof(double), sizeof(double));
    }
}


double Doorbell::wait(double timeoutSeconds) const
{
    pollfd p;
    p.fd = fd_;
    p.events = POLLIN;
    p.revents = 0;
    const int ms = timeoutSeconds > 0 ? int(std::ceil(1e3*timeoutSeconds)) : 0;
    if (::poll(&p, 1, ms) <= 0)
    {
        return std::numeric_limits<double>::quiet_NaN();
    }
    return drain();
}


void Doorbell::woke(double rungAt)
{
    if (std::isfinite(rungAt))
    {
        const double lag = std::max(0.0, now() - rungAt);
        ++wakes_;
        latencySum_ += lag;
        latencyMax_ = std::max(latencyMax_, lag);
    }
}


double Doorbell::latencyMean() const
{
    return wakes_ ? latencySum_/double(wakes_) : std::numeric_limits<double>::quiet_NaN();
}


bool fileExists(const std::string& path)
{
    struct stat st;
    return ::stat(path.c_str(), &st) == 0;
}


bool processAlive(long pid)
{
    if (pid <= 0)
    {
        return true;
    }
    if (::kill(pid_t(pid), 0) != 0 && errno == ESRCH)
    {
        return false;
    }
    // A zombie still answers kill(0); on Linux /proc tells the state.
    std::ostringstream statPath;
    statPath << "/proc/" << pid << "/stat";
    std::ifstream is(statPath.str().c_str());
    if (is)
    {
        std::string line;
        std::getline(is, line);
        const std::string::size_type close = line.rfind(')');
        if (close != std::string::npos && close + 2 < line.size())
        {
            const char state = line[close + 2];
            if (state == 'Z' || state == 'X')
            {
                return false;
            }
        }
    }
    return true;
}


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
)
{
    if (data.size() != nrows*ncols)
    {
        return "internal error: data size does not match the shape";
    }

    Header h;
    std::memset(&h, 0, sizeof(h));
    std::memcpy(h.magic, magic, 8);
    h.version = protocolVersion;
    h.kind = kind;
    h.step = step;
    h.nrows = nrows;
    h.ncols = ncols;
    h.dtype = dtypeFloat64LE;
    h.flags = flags;
    h.time = time;
    h.payloadBytes = nrows*ncols*sizeof(double);

    // temporary name in the same directory: ".<name>.tmp"
    std::string dir, name;
    const std::string::size_type slash = path.rfind('/');
    if (slash == std::string::npos)
    {
        name = path;
    }
    else
    {
        dir = path.substr(0, slash + 1);
        name = path.substr(slash + 1);
    }
    const std::string tmp = dir + "." + name + ".tmp";

    {
        std::ofstream os(tmp.c_str(), std::ios::binary | std::ios::trunc);
        if (!os)
        {
            return "cannot open " + tmp + " for writing: " + std::strerror(errno);
        }
        os.write(reinterpret_cast<const char*>(&h), sizeof(h));
        if (!data.empty())
        {
            os.write
            (
                reinterpret_cast<const char*>(data.data()),
                std::streamsize(h.payloadBytes)
            );
        }
        os.flush();
        if (!os)
        {
            return "writing " + tmp + " failed (disk full?)";
        }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
    {
        return "cannot rename " + tmp + " to " + path + ": " + std::strerror(errno);
    }
    return std::string();
}


std::string readRecord
(
    const std::string& path,
    std::uint32_t kind,
    long long step,
    std::uint64_t nrows,
    std::uint64_t ncols,
    std::vector<double>& data,
    double& time
)
{
    std::ifstream is(path.c_str(), std::ios::binary);
    if (!is)
    {
        return "cannot open " + path + ": " + std::strerror(errno);
    }
    Header h;
    is.read(reinterpret_cast<char*>(&h), sizeof(h));
    if (!is || is.gcount() != std::streamsize(sizeof(h)))
    {
        return path + ": truncated header";
    }
    if (std::memcmp(h.magic, magic, 8) != 0)
    {
        return path + ": bad magic (not a sandstorm exchange file)";
    }
    std::ostringstream err;
    if (h.version != protocolVersion)
    {
        err << path << ": protocol version " << h.version
            << ", this sandFoam speaks version " << protocolVersion;
        return err.str();
    }
    if (h.kind != kind)
    {
        err << path << ": record kind " << h.kind << ", expected " << kind;
        return err.str();
    }
    if (h.step != step)
    {
        err << path << ": step " << h.step << ", expected " << step;
        return err.str();
    }
    if (h.dtype != dtypeFloat64LE)
    {
        err << path << ": dtype code " << h.dtype << ", expected 1 (float64 little-endian)";
        return err.str();
    }
    if (h.nrows != nrows || h.ncols != ncols)
    {
        err << path << ": shape (" << h.nrows << ", " << h.ncols
            << "), expected (" << nrows << ", " << ncols << ")";
        return err.str();
    }
    if (h.payloadBytes != nrows*ncols*sizeof(double))
    {
        err << path << ": payload size " << h.payloadBytes
            << " does not match the shape";
        return err.str();
    }
    data.resize(nrows*ncols);
    if (!data.empty())
    {
        is.read(reinterpret_cast<char*>(data.data()), std::streamsize(h.payloadBytes));
        if (!is || is.gcount() != std::streamsize(h.payloadBytes))
        {
            return path + ": truncated payload";
        }
    }
    for (std::size_t i = 0; i < data.size(); ++i)
    {
        if (!std::isfinite(data[i]))
        {
            err << path << ": non-finite value " << data[i] << " in cell "
                << i/ncols << ", column " << i % ncols;
            return err.str();
        }
    }
    time = h.time;
    return std::string();
}


WaitResult waitForFile
(
    const std::string& path,
    const std::string& stopPath,
    double timeoutSeconds,
    long peerPid,
    Pause pause,
    Doorbell& bell
)
{
    const double peerEvery = 0.05;      // s between two looks at the peer
    const long pollMinNs = 5000;        // 5 us, doubled up to 0.2 ms
    const long pollMaxNs = 200000;

    const bool onBell = pause == Pause::doorbell && bell.isOpen();
    const double start = now();
    double lastPeerCheck = start;
    long sleepNs = pollMinNs;
    bool paused = false;
    double rungAt = std::numeric_limits<double>::quiet_NaN();

    // the looks in the protocol's order: record, stop, peer, time-out
    for (;;)
    {
        if (fileExists(path))
        {
            if (onBell && paused)
            {
                bell.woke(rungAt);
            }
            else if (onBell)
            {
                bell.drain();  // the ring of this record, if it came before we looked
            }
            return waitReady;
        }
        if (fileExists(stopPath))
        {
            return waitStop;
        }
        const double t = now();
        if (t - lastPeerCheck > peerEvery)
        {
            lastPeerCheck = t;
            if (!processAlive(peerPid))
            {
                // the peer may have written its last record (or the stop) and then died
                if (fileExists(path))
                {
                    return waitReady;
                }
                return fileExists(stopPath) ? waitStop : waitPeerGone;
            }
        }
        if (t - start > timeoutSeconds)
        {
            return waitTimeout;
        }

        const double left = std::max(0.0, start + timeoutSeconds - t);
        if (onBell)
        {
            rungAt = bell.wait(std::min(peerEvery, left));
        }
        else
        {
            timespec ts;
            ts.tv_sec = 0;
            ts.tv_nsec = long(std::min(double(sleepNs), std::ceil(1e9*left)));
            nanosleep(&ts, nullptr);
            sleepNs = std::min(2*sleepNs, pollMaxNs);
        }
        paused = true;
    }
}

} // namespace sandExchange
