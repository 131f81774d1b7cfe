// Write <exchange>/from_gas.<time index>.bin (U, p, nuEff, k, epsilon of
// every cell, in the global order) and ring the coupler's bell.
{
    const double t0 = sandExchange::now();
    const tmp<volScalarField> tk(turbulence->k());
    const tmp<volScalarField> teps(turbulence->epsilon());
    fromGasRows(U, p, nuEff, tk(), teps(), buf);
    global->gather(buf, sandExchange::fromGasCols, globalBuf);
    if (Pstream::master())
    {
        // a failed write ends the master; in parallel its exit aborts every rank
        const std::string err = sandExchange::writeRecord
        (
            exchDir/sandExchange::stepFileName("from_gas", runTime.timeIndex()),
            sandExchange::kindFromGas, runTime.timeIndex(), runTime.value(),
            outFlags, globalBuf, std::uint64_t(global->size()),
            sandExchange::fromGasCols
        );
        if (!err.empty())
        {
            FatalErrorInFunction << err << exit(FatalError);
        }
        outbox.ring();
    }
    timers.write += sandExchange::now() - t0;
}
