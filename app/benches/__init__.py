"""Benchmarks of `trenchnav bench NAME`, discovered by `app.commands.bench` (one module each).

Each module defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``. Benchmarks print
tables with ratios measured side by side in one run, quoting medians; they are never timed asserts in tests.
"""
