"""Benchmarks (run from ``semloco bench ...``; never part of the test suite)."""
