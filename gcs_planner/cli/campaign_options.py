"""The options every campaign verb shares (`bench functions`, `bench maps`), and their checks."""

from __future__ import annotations

import argparse
from typing import Mapping

from ..errors import InputError


def add_campaign_arguments(
    parser: argparse.ArgumentParser, *, what: str, runs: int, pop: int, iters: int, stack: int, out: str
) -> None:
    """The options every campaign verb shares (`bench functions`, `bench maps`), with its defaults."""
    parser.add_argument("--runs", type=int, default=runs, help=f"independent runs per {what} and algorithm (default %(default)s)")
    parser.add_argument("--pop", type=int, default=pop, help="population size (default %(default)s)")
    parser.add_argument("--iters", type=int, default=iters, help="iterations per run (default %(default)s)")
    parser.add_argument("--workers", type=int, default=1, help="local worker processes")
    parser.add_argument("--scheduler", help="Dask scheduler address (tcp://host:8786) instead of local workers")
    parser.add_argument("--seed", type=int, default=0, help="run i uses seed SEED + i")
    parser.add_argument("--stack", type=int, default=stack, help="runs advanced together in one job (default %(default)s)")
    parser.add_argument("--out", default=out, help="output directory (default %(default)s)")


def check_campaign_arguments(args: argparse.Namespace) -> None:
    """InputError (exit 2) for a count outside its documented range (README, "Commands")."""
    for flag, low, high in (("runs", 1, 100_000), ("pop", 2, 1_000_000), ("iters", 1, 1_000_000),
                            ("workers", 1, 1024), ("stack", 1, 100_000)):
        if not low <= getattr(args, flag) <= high:
            raise InputError(None, f"--{flag}", f"must be an integer in [{low}, {high}], got {getattr(args, flag)}")
    if not 0 <= args.seed <= 2**32 - 1:
        raise InputError(None, "--seed", f"must be an integer in [0, {2**32 - 1}], got {args.seed}")


def parse_names(value: str, known: Mapping[str, object], flag: str) -> list[str]:
    """A comma-separated list of registered names (algorithms, functions); InputError names the flag."""
    names = [v.strip() for v in value.split(",") if v.strip()]
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise InputError(None, flag, f"unknown {unknown or 'empty list'}; choose from {', '.join(known)}")
    return names


def campaign_settings(args: argparse.Namespace) -> dict:
    """The verb's arguments as settings.json records them (everything but the handler)."""
    return {k: v for k, v in vars(args).items() if k != "func"}
