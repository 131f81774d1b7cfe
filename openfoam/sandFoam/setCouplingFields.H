// The coupler's fields of this step (alpha, Ksl, Sdrag from the rows in buf),
// after a check that its record is for this step's time, and d(alpha)/dt.
{
    const scalar dt = runTime.deltaTValue();
    if (mag(inTime - runTime.value()) > 1e-3*dt)
    {
        FatalErrorInFunction
            << inPath << " is for time " << inTime
            << " but step " << runTime.timeIndex() << " of sandFoam is at time "
            << runTime.value() << " (deltaT " << dt
            << "): the coupler's fluid time step differs from"
            << " controlDict deltaT" << exit(FatalError);
    }

    const double t0 = sandExchange::now();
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
    timers.setFields += sandExchange::now() - t0;
}
