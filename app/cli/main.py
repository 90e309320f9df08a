"""The ``yanarm`` command: one subcommand module per job (``app/cli/cmd_*.py``).

Each module defines ``register(subparsers)``; bad input (a ``ValueError`` from the core or
the options) prints one line on stderr and exits 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

COMMAND_MODULES = [
    "cmd_evaluate",
    "cmd_sweep",
    "cmd_coverage",
    "cmd_mount",
    "cmd_serve",
    "cmd_snapshot",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="yanarm",
        description="Design explorer for the YANARM glenohumeral 3R spherical joint.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(f"app.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ValueError as exc:
        print(f"yanarm {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
