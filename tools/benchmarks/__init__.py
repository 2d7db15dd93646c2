"""Benchmark modules discovered by ``tools/bench.py``; each exposes ``BENCHMARKS``."""
