"""Benchmarks: the paper's three canonical scenes and the table (``python -m celbound.bench``)."""
