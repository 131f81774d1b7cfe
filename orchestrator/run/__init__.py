"""The run of one scene: claim the run directory, write the inputs, drive the DEM alone or coupled to
the gas, and write the summary."""
