"""``seatfit report DIR [--out FILE.html]``: rewrite the report of a saved ranking.

Reads what ``seatfit rank`` saved (``ranking.json``, ``<model>/fit.json``) and writes
the report, the tables and the figures again, without refitting: the tables come out
byte for byte the same. A folder of several rankings (``seatfit rank A B --out DIR``)
gets each report and the summary rewritten.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from seatfit._errors import FitError

HELP = "rewrite the HTML report and tables of a saved ranking (no refitting)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", type=Path, metavar="DIR", help="the --out folder of `seatfit rank`")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="FILE.html",
        help="where to write the report (default DIR/report.html); tables and figures go "
        "next to it",
    )


def run(args: argparse.Namespace) -> int:
    from seatfit.reports import write_report, write_summary
    from seatfit.results import Ranking

    folder = args.dir
    parts = (
        sorted(p.parent for p in folder.glob("*/ranking.json"))
        if folder.is_dir() and not (folder / "ranking.json").is_file()
        else []
    )
    if not parts:
        print(write_report(folder, args.out))
        return 0
    if args.out is not None:
        raise FitError(
            f"--out names one report, but {folder} holds {len(parts)} rankings",
            fix="drop --out, or give one ranking's folder",
        )
    rankings = {}
    for part in parts:
        print(write_report(part))
        rankings[part.name] = Ranking.load(part)
    for path in write_summary(folder, rankings):
        print(path)
    return 0
