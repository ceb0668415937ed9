"""`executive bench dataset|planning|latency|scaling|unstack|compare|logging`: speed and accuracy, as JSON."""

from executive.commands._dispatch import register_group

BENCHMARKS = {
    "dataset": "executive.bench.dataset",
    "planning": "executive.bench.planning",
    "latency": "executive.bench.latency",
    "scaling": "executive.bench.scaling",
    "unstack": "executive.bench.unstack",
    "compare": "executive.bench.compare",
    "logging": "executive.bench.logging_overhead",
}


def register(subparsers) -> None:
    register_group(subparsers, "bench", "run a benchmark and print its results", BENCHMARKS)
