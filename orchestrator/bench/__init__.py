"""Benchmarks: what each solver, the coupling and each optional effect cost in time and memory."""
