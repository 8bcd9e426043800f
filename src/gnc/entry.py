"""The ``gnc`` program's entry point: Ctrl-C handling from the first moment.

This module is the first of gnc's that a ``gnc`` process imports (the console script and
``python -m gnc`` both start here), and it installs the SIGINT handler before anything else
is imported, so that an interrupt at any moment -- while heavy modules are imported, during a
command, while the interpreter shuts down -- ends the process with ``gnc: interrupted`` on
standard error and status 130, never a traceback.

While :func:`gnc.cli.main` runs a command the handler raises :class:`KeyboardInterrupt`, so that
``finally`` blocks run (temporary files of an atomic write are removed) and ``main`` reports
it; at any other moment (start-up, shutdown, a forked worker process) it exits at once.
Importing :mod:`gnc.cli` as a library does not install it.
"""

import os
import signal
import sys

INTERRUPTED = 130
_MAIN_PID = os.getpid()
_raising = False  # set by gnc.cli.main while a command runs


def _on_sigint(signum, frame):  # pragma: no cover - exercised through subprocesses
    if _raising and os.getpid() == _MAIN_PID:
        raise KeyboardInterrupt
    if os.getpid() == _MAIN_PID:
        try:
            os.write(2, b"gnc: interrupted\n")
        except OSError:
            pass
    os._exit(INTERRUPTED)


def install() -> None:
    try:
        signal.signal(signal.SIGINT, _on_sigint)
    except (ValueError, OSError):  # not the main thread, or no SIGINT on this platform
        pass


def raising(on: bool) -> bool:
    """Switch between 'raise KeyboardInterrupt' (inside a command) and 'exit now'; returns the old mode."""
    global _raising
    old, _raising = _raising, on
    return old


install()


def console() -> None:
    """``gnc ...``: run :func:`gnc.cli.main` with ``sys.argv`` and exit with its status."""
    from gnc.cli import main

    status = main()
    try:
        sys.stdout.flush()
    except OSError:  # a closed pipe: the status still counts, without a shutdown warning
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    sys.exit(status)
