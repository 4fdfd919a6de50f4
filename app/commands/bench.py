"""`trenchnav bench NAME`: benchmarks and paper reproductions, discovered from `app/benches/`."""

from __future__ import annotations

import argparse
import importlib
import pkgutil

from .. import benches

NAME = "bench"
HELP = "Run a benchmark or rebuild one of the paper's tables and figures."


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="bench", metavar="NAME")
    for mod_info in sorted(pkgutil.iter_modules(benches.__path__), key=lambda m: m.name):
        mod = importlib.import_module(f"{benches.__name__}.{mod_info.name}")
        sp = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(sp)
        sp.set_defaults(_bench_run=mod.run)
    p.set_defaults(_bench_parser=p)


def run(args: argparse.Namespace) -> int:
    if not getattr(args, "_bench_run", None):
        args._bench_parser.print_help()
        return 2
    return int(args._bench_run(args) or 0)
