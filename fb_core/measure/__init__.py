"""Measurement of the trainer, apart from it: throughput benchmarks (`train bench`), the GPU
device check, and hardware-free proxies of GPU cost (operations, bytes, host syncs). The trainer
never imports this package."""
