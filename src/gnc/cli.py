"""The ``gnc`` command line: argument parsing, dispatch and the top-level error boundary.

Every command returns an exit status from :mod:`gnc.exit_codes`.  Invalid input raises
:class:`gnc.diagnostics.GncError`, rendered here (status 2); any other exception is a bug,
reported without a traceback unless ``--debug`` is given (status 70).  Heavy modules
(cvxpy, numpy, the backends) are imported inside the command that needs them, so
``gnc --help`` and ``gnc compile`` stay fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Callable, Sequence

from gnc import __version__, exit_codes
from gnc.diagnostics import GncError, printable, report_diagnostics

# Each command lives in its own module, imported only when it runs.
COMMANDS: dict[str, str] = {
    "compile": "gnc.commands.compile:run",
    "check": "gnc.commands.check:run",
    "run": "gnc.commands.run:run",
    "fmt": "gnc.commands.fmt:run",
    "campaign": "gnc.commands.campaign:run",
    "explain": "gnc.commands.explain:run",
}


def _resolve(ref: str) -> Callable:
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)


def build_parser() -> argparse.ArgumentParser:
    from gnc.backends import TARGETS

    parser = argparse.ArgumentParser(
        prog="gnc",
        description="Compile, verify and run goal networks (.gn) and check HyTech models (.hy).",
        epilog="exit status: 0 ok/safe, 1 unsafe, 2 invalid input or usage, 3 inconclusive, 70 internal error, "
               "130 interrupted",
    )
    parser.add_argument("--version", action="version", version=f"gnc {__version__}")
    parser.add_argument("--debug", action="store_true", help="show Python tracebacks of internal errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("compile", help="lower a goal network to a target", description="Lower FILE to a target text.")
    p.add_argument("file", help="a .gn goal network ('-': standard input)")
    p.add_argument(
        "--target",
        "-t",
        required=True,
        choices=sorted(TARGETS),
        help="; ".join(f"{name}: {t.summary}" for name, t in sorted(TARGETS.items())),
    )
    p.add_argument("-o", "--output", help="write to this file instead of standard output")
    p.add_argument("--format", choices=["text", "json"], default="text", help="diagnostics format")

    p = sub.add_parser(
        "check",
        help="check restrictions and verify safety",
        description="Check a goal network (.gn) or a HyTech model (.hy): restrictions and reachability.",
    )
    p.add_argument("file", nargs="+", help="a .gn goal network or a .hy HyTech model ('-': standard input; several with --static)")
    p.add_argument("--static", action="store_true", help="only parse and run the static checks (Section IV)")
    p.add_argument("--format", choices=["text", "json"], default="text")
    p.add_argument("--engine", choices=["auto", "paths", "fixpoint", "both"], default="auto",
                   help="reachability engine (both: run the two and compare)")
    p.add_argument("--max-states", type=int, default=100_000, help="symbolic-state bound (then: inconclusive)")
    p.add_argument("--timeout", type=float, default=None, help="seconds before giving up (then: inconclusive)")
    p.add_argument("--complete-region", action="store_true",
                   help="unsafe with parameters: complete the unsafe parameter region up to --max-states "
                        "(by default the search stops 4x the states after the first witness, plus 1000)")
    p.add_argument("--scenario", metavar="FILE.json", help="unsafe: write a fault scenario from the counterexample "
                   "(fly it with gnc run --scenario)")

    p = sub.add_parser("run", help="simulate the mission with fault injection",
                       description="Fly the mission on the built-in rover.")
    p.add_argument("file", help="a .gn goal network")
    p.add_argument("--inject", action="append", default=[], metavar="SENSOR_MODE[(SEVERITY)]@t=T",
                   help="inject a fault, e.g. gps_fail@t=40 or ladar_drift(0.02)@t=10 (repeatable)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--format", choices=["text", "json"], default="text")
    p.add_argument("--scenario", metavar="FILE.json",
                   help="fly a fault scenario written by gnc check --scenario (exit 1 if it reaches its unsafe region)")
    p.add_argument("--trace", help="write the trace to this CSV or Parquet file")
    p.add_argument("--plot", help="write plots (PNG) with this path prefix")
    p.add_argument("--max-time", type=float, default=600.0, metavar="SECONDS",
                   help="simulated-time budget (then: exit 3)")
    p.add_argument("--backend", choices=["numpy", "numba", "auto"], default="numpy",
                   help="the filter bank's implementation (default numpy: one flight does not pay numba's "
                        "loading; numba/auto: the compiled kernels, as gnc campaign flies)")

    p = sub.add_parser("campaign", help="run the fault-injection matrix (the paper's Section V.A)",
                       description="Nominal run, then every sensor failed and degraded at five times spread "
                                   "over the nominal run's duration.")
    from gnc.commands.campaign import add_arguments as campaign_arguments

    campaign_arguments(p)

    p = sub.add_parser("fmt", help="print the source in canonical layout",
                       description="Print each FILE in canonical layout (idempotent, meaning-preserving).")
    p.add_argument("file", nargs="+", help="a .gn goal network ('-': standard input)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--check", action="store_true", help="exit 1 if a file is not in canonical layout")
    group.add_argument("--in-place", "-i", action="store_true", help="rewrite the files")

    p = sub.add_parser("explain", help="explain a diagnostic code",
                       description="Print what a diagnostic code (GNxxx, HYxxx, RTxxx) means and what to do.")
    p.add_argument("code", help="a diagnostic code, e.g. GN210")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    from gnc import entry

    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    # Passes recurse over goal trees and expressions; the parser bounds their nesting (GN005) and
    # resolution the depth of goal trees (GN008), so this limit is never reached.
    old_limits = sys.getrecursionlimit(), getattr(sys, "get_int_max_str_digits", lambda: None)()
    sys.setrecursionlimit(max(old_limits[0], 10000))
    # Literals are bounded (gnc.parser.literals); computed exact numbers may be longer than
    # Python's int-to-text limit and must still print.
    if old_limits[1] is not None:
        sys.set_int_max_str_digits(0)
    was_raising = entry.raising(True)
    args = None
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
            return int(exc.code or 0)
        return int(_resolve(COMMANDS[args.command])(args))
    except GncError as exc:
        report_diagnostics(exc, getattr(args, "format", "text"))
        return exit_codes.INVALID
    except KeyboardInterrupt:
        print("gnc: interrupted", file=sys.stderr)
        return exit_codes.INTERRUPTED
    except BrokenPipeError:
        return exit_codes.OK
    except Exception as exc:  # the one place a bug is caught: report it without a traceback
        if _caused_by_interrupt(exc):  # e.g. RuntimeError from __set_name__ wrapping Ctrl-C
            print("gnc: interrupted", file=sys.stderr)
            return exit_codes.INTERRUPTED
        from gnc.optional import import_error_diagnostic

        if isinstance(exc, ImportError) and (missing := import_error_diagnostic(exc)) is not None:
            report_diagnostics(missing, getattr(args, "format", "text"))
            return exit_codes.INVALID  # a missing or broken third-party package: a hint, not a bug
        if debug:
            import traceback

            traceback.print_exc()
        print(internal_error_message(exc), file=sys.stderr)
        return exit_codes.INTERNAL
    finally:
        entry.raising(was_raising)
        entry.reinstall()
        sys.setrecursionlimit(old_limits[0])
        if old_limits[1] is not None:
            sys.set_int_max_str_digits(old_limits[1])
        loader = sys.modules.get("gnc.parser.loader")
        if loader is not None:
            loader.forget_read_texts()  # standard input is read once per command


def _caused_by_interrupt(exc: BaseException) -> bool:
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def internal_error_message(exc: BaseException) -> str:
    """One line naming the bug, then one line asking for a report."""
    text = " ".join(str(exc).split())  # never several lines, whatever the exception says
    if len(text) > 200:
        text = text[:200] + "..."
    what = f"{type(exc).__name__}: {printable(text)}" if text else type(exc).__name__
    return (f"gnc: internal error: {what}\n"
            "gnc: this is a bug in gnc; please report it with the input and the output of the same "
            "command run with --debug")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
