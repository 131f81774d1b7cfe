// Wait for the coupler's record of step `next` (<exchange>/to_gas.<next>.bin)
// or its stop request. The master waits, reads, checks and deletes the record
// and shares its decision; then every rank either sets stopRequested, fails
// with the master's message, or holds its cells' rows in buf and the record's
// time in inTime.
{
    inPath = exchDir/sandExchange::stepFileName("to_gas", next);
    double t0 = sandExchange::now();
    const double c0 = sandExchange::cpuNow();
    // decision[0]: goSolve, goStop or goFail; decision[1]: the record's time
    double decision[2] = {goSolve, 0};
    std::string why;
    if (Pstream::master())
    {
        const sandExchange::WaitResult res = sandExchange::waitForFile
        (
            inPath, stopPath, timeout, couplerPid,
            inbox.isOpen()
          ? sandExchange::Pause::doorbell
          : sandExchange::Pause::poll,
            inbox
        );
        timers.wait += sandExchange::now() - t0;
        timers.cpuWait += sandExchange::cpuNow() - c0;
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
        timers.wait += sandExchange::now() - t0;
        timers.cpuWait += sandExchange::cpuNow() - c0;
        t0 = sandExchange::now();
    }

    if (decision[0] == goStop)
    {
        Info<< "Stop requested by the coupler (" << stopPath
            << ") before step " << next << nl << endl;
        stopRequested = true;
    }
    else
    {
        if (decision[0] == goFail)
        {
            shareFromMaster(why);
            FatalErrorInFunction << why.c_str() << exit(FatalError);
        }
        global->scatter(globalBuf, sandExchange::toGasCols, buf);
        inTime = decision[1];
        timers.read += sandExchange::now() - t0;
    }
}
