"""The ``vfdrake`` command."""

import argparse
import sys

import vfdrake


def _parser():
    parser = argparse.ArgumentParser(
        prog="vfdrake",
        description="Virtual fixtures with manual and autonomous error compensation, on Drake.",
    )
    parser.add_argument("--version", action="version", version=f"vfdrake {vfdrake.__version__}")
    parser.add_subparsers(dest="command", metavar="COMMAND")
    return parser


def main(argv=None):
    """Entry point of the ``vfdrake`` console script; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
