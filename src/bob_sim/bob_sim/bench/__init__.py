"""Benchmarks (./bob bench sim, ./bob bench app) and the time summaries they share with the nodes."""
