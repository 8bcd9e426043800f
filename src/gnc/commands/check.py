"""``gnc check``: static checks of a goal network, and reachability of its automata or of a HyTech model.

One entry for both kinds of input: the bounds are validated once (:mod:`gnc.backends.reach.policy`,
usage errors exit 2), ``--timeout`` starts counting here and bounds the whole command, and every
answer -- text or the JSON of ``docs/check-output.schema.json`` -- is written to standard output
in one piece at the end (so a hard deadline never leaves half an answer, and a closed standard
output does not change the exit status).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import time
from contextlib import redirect_stdout
from pathlib import Path

from gnc import exit_codes
from gnc.commands.check_output import envelope
from gnc.diagnostics import GncError

HYTECH_SUFFIXES = {".hy", ".hytech"}


def _hytech_on_stdin(file: str) -> bool:
    from gnc.parser.loader import is_stdin, looks_like_hytech

    return is_stdin(file) and looks_like_hytech(file)


def kind_of(file: str) -> str:
    if Path(file).suffix.lower() in HYTECH_SUFFIXES or _hytech_on_stdin(file):
        return "hytech"
    return "goal-network"


def run(args) -> int:
    from gnc import entry
    from gnc.backends.reach import policy

    entry.leave_without_cleanup()  # the answer is written in one piece; nothing is left to close

    start = time.monotonic()
    files = args.file if isinstance(args.file, list) else [args.file]
    fmt = getattr(args, "format", "text")
    static = getattr(args, "static", False)
    try:
        budget = policy.budget_from_args(args, start)
        if len(files) > 1 and not static:
            raise policy.usage_error("several files need --static (the reachability check takes one model)",
                                     "check each model with its own `gnc check FILE`")
    except GncError as exc:
        return _emit_invalid(exc, files[0], fmt)
    if len(files) == 1:
        status, text = _one(argparse.Namespace(**{**vars(args), "file": files[0]}), files[0], budget)
        return _write(text, status)
    # --static on several files: each checked and reported in order, the worst status; JSON: one array
    statuses, objects = [], []
    for file in files:
        one = argparse.Namespace(**{**vars(args), "file": file})
        try:
            status, text = _one(one, file, policy.Budget(budget.max_states, None, time.monotonic()))
        except GncError as exc:  # text mode: this file's diagnostics, then the next file
            from gnc.diagnostics import report_diagnostics

            report_diagnostics(exc)
            status, text = exit_codes.INVALID, ""
        statuses.append(status)
        if fmt == "json":
            objects.append(json.loads(text))
        else:
            _write(text, status)
    worst = max(statuses, key=lambda s: (s == exit_codes.INVALID, s))
    return _write(json.dumps(objects, indent=2) + "\n", worst) if fmt == "json" else worst


def _one(args, file: str, budget) -> tuple[int, str]:
    """Check one file; returns the status and everything meant for standard output."""
    from gnc.backends.reach import policy

    kind, fmt = kind_of(file), getattr(args, "format", "text")
    buffer = io.StringIO()
    try:
        with policy.hard_deadline(budget), redirect_stdout(buffer):
            if kind == "hytech":
                from gnc.commands.check_hy import check_hytech

                status = check_hytech(args, budget)
            else:
                from gnc.commands.check_gn import check_goalnet

                status = check_goalnet(args, budget)
    except policy.OutOfTime:
        return exit_codes.INCONCLUSIVE, _out_of_time(file, kind, fmt, budget)
    except GncError as exc:
        if fmt == "json":
            mode = "static" if getattr(args, "static", False) else "verify"
            return exit_codes.INVALID, json.dumps(_invalid_json(exc, file, mode), indent=2) + "\n"
        _write(buffer.getvalue(), 0)  # what was printed before the error (the static summary)
        raise
    return status, buffer.getvalue()


def _out_of_time(file: str, kind: str, fmt: str, budget) -> str:
    from gnc.backends.reach import policy

    result = policy.out_of_time_result(budget, "the whole command")
    if fmt == "json":
        data = envelope(file, kind, "verify", True, [])
        data.update(result.to_json())
        return json.dumps(data, indent=2) + "\n"
    from gnc.diagnostics import display_path

    return f"{display_path(file)}: inconclusive: {result.reason}\n"


def _invalid_json(exc: GncError, file: str, mode: str) -> dict:
    return envelope(file, kind_of(file), mode, False, exc.diagnostics)


def _emit_invalid(exc: GncError, file: str, fmt: str) -> int:
    if fmt == "json":
        return _write(json.dumps(_invalid_json(exc, file, "verify"), indent=2) + "\n", exit_codes.INVALID)
    raise exc


def _write(text: str, status: int) -> int:
    """Write ``text`` to standard output; a closed pipe (``gnc check x | true``) keeps ``status``."""
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        try:  # no "Exception ignored" at exit: the rest goes nowhere
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
    return status
