"""The ``quadsim`` command: one entry point for the project's programs.

    quadsim demo [options]        fly one mission, write CSV, Parquet and plots (quadsim.demo)
    quadsim campaign grid|random  many missions on Dask (quadsim.campaign)
    quadsim calibrate [options]   the endurance-test calibration (quadsim.calibration)
    quadsim bench [options]       what the masters cost (quadsim.bench)
    quadsim compare [options]     PD, MRAC, CMRAC, PMRAC on the same runs (quadsim.compare)

Each subcommand hands the rest of the command line to its module's ``main``, so
``quadsim demo --help`` is ``python -m quadsim.demo --help``.
"""

from __future__ import annotations

import importlib
import sys

from .cliutil import Parser

#: subcommand -> (module, one-line help)
COMMANDS = {
    "demo": ("quadsim.demo", "fly one mission through fmpy: CSV, Parquet and plots"),
    "campaign": ("quadsim.campaign", "many missions over a grid or random draws, on Dask"),
    "calibrate": ("quadsim.calibration", "endurance test and fit of the return threshold"),
    "bench": ("quadsim.bench", "what the masters cost (updates BENCHMARKS.md)"),
    "compare": ("quadsim.compare", "PD, MRAC, CMRAC and PMRAC on the same runs: table and "
                "figures"),
}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = Parser(
        prog="quadsim", description="Couple and fly the quadfmu FMUs.",
        epilog="'quadsim COMMAND --help' shows the options of a command.")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (_, text) in COMMANDS.items():
        sub.add_parser(name, help=text, add_help=False)
    # Only the first word is parsed here; the module parses the rest (and its --help).
    a = ap.parse_args(argv[:1])
    module = importlib.import_module(COMMANDS[a.command][0])
    return module.main(argv[1:], prog=f"quadsim {a.command}")


if __name__ == "__main__":
    raise SystemExit(main())
