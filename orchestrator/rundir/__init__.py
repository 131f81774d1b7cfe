"""Stage 4, the run directory: the names of its files, atomic writes, its lock, claiming it for a run,
and the checkpoints a run writes and restarts from."""
