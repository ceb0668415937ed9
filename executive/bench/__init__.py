"""Benchmarks: `executive bench <name>` prints JSON (with --json) or a table."""
