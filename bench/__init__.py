"""Benchmarks and rate measurements; run each from the repository root: ``python -m bench.NAME``."""
