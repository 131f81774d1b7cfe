// Command-line options of the coupled mode.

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
