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
import sys

try:  # the C module: ``signal`` itself imports ``enum``, too slow for the first line of a program
    import _signal as _sig
except ImportError:  # pragma: no cover - another Python implementation
    import signal as _sig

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


_installed = False


def install() -> None:
    global _installed
    try:
        _sig.signal(_sig.SIGINT, _on_sigint)
        _installed = True
    except (ValueError, OSError):  # not the main thread, or no SIGINT on this platform
        pass


def reinstall() -> None:
    """Put the handler back if this process installed it (an extension such as cysignals, which
    pplpy uses, replaces the Python-level SIGINT handler when it is imported)."""
    if _installed and os.getpid() == _MAIN_PID:
        install()


_without_cleanup = False


def leave_without_cleanup() -> None:
    """Let :func:`console` end the process without the interpreter's shutdown once the command has
    written its answer (``os._exit`` after flushing both streams): a command that holds nothing to
    close -- ``gnc check``, whose last search may hold some 10^4 polyhedra -- need not have every
    object freed one by one (0.36 s of ``chain-u N=128``'s 3.4 s)."""
    global _without_cleanup
    _without_cleanup = True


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
    if _without_cleanup and status != INTERRUPTED:
        try:
            sys.stderr.flush()
        except OSError:
            pass
        os._exit(status)
    if status == INTERRUPTED:
        # An interrupt that crossed an ``exec`` of a string (dataclasses build methods that way)
        # leaves CPython set to re-raise SIGINT at exit; leave now, with the status promised.
        try:
            sys.stderr.flush()
        except OSError:
            pass
        os._exit(INTERRUPTED)
    sys.exit(status)
