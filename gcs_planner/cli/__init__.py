"""The `gcs-planner` command. Thin: it parses arguments and wires library calls together.

Each verb lives in its own module `gcs_planner/cli/cmd_*.py`, which exposes
`register(subparsers, bench_subparsers)`. Modules are discovered, so adding a verb never
touches this file. `bench` is a verb with sub-verbs (`bench functions`, `bench maps`, ...).
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys

from ..version import __version__
from ..errors import InputError, PlannerError
from .options import OneLineParser

# Core errors name the parameter; the user typed a flag. Fields not listed keep their name
# (scenario fields are dotted, `limits.h_min_m`, and never collide with these).
FLAG_OF_PARAMETER = {"seed": "--seed", "population": "--pop", "time_budget_s": "--time-budget", "connection": "--connect", "alt_frame": "--alt-frame", "finish": "--finish",
                     "dem": "--dem", "listen": "--listen", "baud": "--baud", "source_system": "--source-system",
                     "source_component": "--source-component"}


def user_message(exc: PlannerError) -> str:
    """The one line the user sees: an InputError's parameter named by the flag they typed, a
    refusal's override by `--force`."""
    from ..api.gate import HardLimitsBroken

    if isinstance(exc, InputError) and exc.field in FLAG_OF_PARAMETER:
        return str(InputError(exc.file, FLAG_OF_PARAMETER[exc.field], exc.reason))
    if isinstance(exc, HardLimitsBroken):
        return exc.message("--force")
    return str(exc)


def report_error(args: argparse.Namespace, message: str, code: int) -> int:
    """One line on stderr; with --json, also `{"error": ..., "exit": ...}` on stdout, so a
    script reads every outcome from stdout and never parses English."""
    if getattr(args, "json", False):
        print(json.dumps({"error": message, "exit": code}))
    print(f"gcs-planner: error: {message}", file=sys.stderr)
    return code


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(  # its sub-parsers inherit the one-line error format
        prog="gcs-planner",
        description="Plan R*WOA UAV paths over terrain, check them, write and upload MAVLink missions.",
    )
    parser.add_argument("--version", action="version", version=f"gcs-planner {__version__}")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    sub = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    bench = sub.add_parser("bench", help="benchmarks and the paper's experiments")
    bench_sub = bench.add_subparsers(dest="bench_verb", metavar="WHAT", required=True)
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("cmd_"):
            importlib.import_module(f"{__name__}.{info.name}").register(sub, bench_sub)
    # --quiet also after the verb (`gcs-planner plan --quiet`); SUPPRESS keeps a verb's absent
    # flag from overwriting one given before the verb
    for verb_parser in [*sub.choices.values(), *bench_sub.choices.values()]:
        verb_parser.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS, help="no progress bars")
    return parser


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    """A Python warning as one line of ours, not its source file, line and code (issue 21)."""
    return f"gcs-planner: warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.func(args)
    except PlannerError as exc:
        return report_error(args, user_message(exc), exc.exit_code)
    except KeyboardInterrupt:
        print("gcs-planner: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # before OSError, of which it is a kind  # output piped into `head` and the like: not an error of ours
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # a folder we cannot create or write: the user's path, so bad input
        where = f"{exc.filename}: " if exc.filename else ""
        return report_error(args, f"{where}{exc.strerror or exc}", 2)
    return int(code or 0)


def run() -> None:
    """The `gcs-planner` console script and `python -m gcs_planner`: `main`, then exit.

    Why not a plain `sys.exit`: the interpreter's finalisation tears down every module and
    object, and numba's type registries and LLVM wrappers are hundreds of thousands of them:
    0.25-0.4 s of a fresh `plan` went in exiting after its output was written. So once the
    verb is done, the exit handlers run as they would (temporary folders, multiprocessing's
    joins), the output streams are flushed, and the process ends with `os._exit`, leaving the
    memory to the operating system. Every file of ours is written and closed by then. Where a
    non-daemon thread still runs (the normal exit would wait for it), or a profiler or debugger
    watches (`python -m cProfile -m gcs_planner` writes its report at the normal end; pdb, once
    loaded, even after `continue` has dropped its trace), the exit is the normal one.
    """
    import atexit
    import os
    import threading
    import warnings

    warnings.formatwarning = _one_line_warning  # the process's own: in-process callers of main keep theirs
    code = main()
    watched = sys.getprofile() is not None or sys.gettrace() is not None or "pdb" in sys.modules
    if watched or any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread()):
        sys.exit(code)
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        if stream is None:  # started with the stream closed (`>&-`): nothing to flush
            continue
        try:
            stream.flush()
        except BrokenPipeError:  # the reader left (`| head`): as `main`, not an error
            pass
        except OSError as exc:  # a full disk under a redirected stream: Python's own exit code for it
            os.write(2, f"gcs-planner: error: writing the output failed: {exc}\n".encode())
            code = code or 120
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
