"""Command-line options the benchmark tools share: lists of names and of seeds.

Each mistake is one line from ``parser.error`` (exit 2), before anything is measured.
"""

from __future__ import annotations

import argparse


def names(text: str) -> list[str]:
    """The comma-separated names of ``text``, blanks dropped."""
    return [s.strip() for s in text.split(",") if s.strip()]


def parse_seeds(parser: argparse.ArgumentParser, option: str, text: str) -> list[int]:
    """Comma-separated integers, at least one; otherwise one line and exit 2."""
    try:
        seeds = [int(s) for s in names(text)]
    except ValueError:
        parser.error(f"{option} takes comma-separated integers, got {text!r}")
    if not seeds:
        parser.error(f"{option}: give at least one seed")
    return seeds


def parse_names(parser: argparse.ArgumentParser, option: str, text: str, known) -> list[str]:
    """Comma-separated names, at least one, each of ``known``; otherwise one line and
    exit 2 that lists the known names."""
    given = names(text)
    unknown = sorted(set(given) - set(known))
    if unknown or not given:
        parser.error(f"{option}: unknown {', '.join(unknown) or '(none)'}; use {','.join(known)}")
    return given
