"""The file exchange between the processes of a coupled run (docs/exchange-protocol.md).

    records   the record format: a 64-byte header and a float64 array, written atomically
    doorbell  named pipes a writer rings after a record is in place
    wait      waiting for the peer's next record: on its doorbell, else by polling
    timings   where each process spends its fluid steps (timings.<process>.json)

The gas side's directory is ``orchestrator.gas.exchange``, the DEM side's
``orchestrator.dem.liggghts.exchange``.
"""
