"""Stage 6, the runtime: child processes and their groups, MPI ranks, the watchdog, progress, the
memory of numpy temporaries, SLURM scripts, and the exchange directory with its one wait loop."""
