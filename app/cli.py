"""The `trenchnav` command line.

Each sub-command is a module in `app/commands/` that defines ``NAME``, ``HELP``, ``add_arguments(parser)``
and ``run(args) -> int``; they are discovered, so adding a command touches no shared file. User errors
(`MapError`, `ParamError`, `UserError`) print one line on stderr and exit 2; the tracebacks are for bugs.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
import warnings

from planners.grid import MapError
from planners.params import ParamError

from . import commands
from .errors import UserError


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="trenchnav",
        description="Path planning, local planning and obstacle "
        "crossing for a cable-trench inspection robot.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for mod_info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        mod = importlib.import_module(f"{commands.__name__}.{mod_info.name}")
        sp = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(sp)
        sp.set_defaults(_run=mod.run)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    if not argv:
        # `trenchnav` alone starts the dashboard when it exists, else prints help.
        if "serve" in parser._subparsers._group_actions[0].choices:  # type: ignore[union-attr]
            argv = ["serve"]
        else:
            parser.print_help()
            return 0
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    shown = warnings.showwarning
    warnings.showwarning = _one_line_warning(args.command)
    try:
        return int(args._run(args) or 0)
    except (MapError, ParamError, UserError) as e:
        print(f"trenchnav {args.command}: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    finally:
        warnings.showwarning = shown


def _one_line_warning(command: str):
    """Warnings (e.g. `planners.io.MapWarning`: a sibling .scen that could not be used) as one stderr line."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        print(f"trenchnav {command}: warning: {' '.join(str(message).split())}", file=file or sys.stderr)

    return show


if __name__ == "__main__":
    sys.exit(main())
