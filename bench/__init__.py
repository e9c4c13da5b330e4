"""Benchmarks: one script per area, runnable as ``python -m bench.<name>``."""
