/*---------------------------------------------------------------------------*\
    sandFoam -- part of the sandstorm CFD-DEM orchestrator (GPL-3.0-or-later)
\*---------------------------------------------------------------------------*/

#include "couplingTimings.H"
#include "messageStream.H"

#include <cstdio>
#include <fstream>

void Foam::writeCouplingProfile
(
    const std::string& path,
    const couplingTimes& times,
    const sandExchange::Doorbell& inbox
)
{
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
            os  << ", \"count\": " << times.steps << "}" << (last ? "\n" : ",\n");
        };
        os  << "{\"process\": \"sandFoam\", \"fluid_steps\": " << times.steps
            << ", \"phases\": {\n";
        phase("wait", times.wait, times.cpuWait, false);
        phase("read", times.read, -1, false);
        phase("set_fields", times.setFields, -1, false);
        phase("solve", times.solve, -1, false);
        phase("time_directory", times.timeDirectory, -1, false);
        phase("write", times.write, -1, true);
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
