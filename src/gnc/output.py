"""Writing results: whole files or nothing (no partial output on failure).

The rules every command follows when it writes a file (docs/cli.md, "Writing files"):

* the text goes to a temporary file in the destination's folder, which is then renamed over the
  destination, so a reader never sees half a file and a failure leaves the old file alone;
* a file that exists keeps its permission bits; a new file gets ``0o666`` less the umask, as
  if the shell had created it with ``>``;
* a symbolic link is followed: its target is rewritten and the link stays a link;
* a destination that is a directory, or whose folder does not exist, is a usage error (GN903);
  commands that write a user-named file never create folders (``create_parents`` exists for the
  runtime's trace and plot files).
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from pathlib import Path

from gnc.diagnostics import Diagnostic, GncError, display_path, printable


def _cannot_write(path: str | os.PathLike, why: str, help: str | None = None) -> GncError:
    return GncError(Diagnostic("GN903", f"cannot write '{printable(display_path(path))}': {why}", help=help))


def destination(path: str | os.PathLike) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself or, for a symbolic link, its target."""
    path = Path(path)
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def check_writable(path: str | os.PathLike, create_parents: bool = False) -> Path:
    """Refuse a destination gnc will not write (a directory, a missing folder); return the real one."""
    target = destination(path)
    if target.is_dir():
        raise _cannot_write(path, "it is a directory")
    if target.exists() and not stat.S_ISREG(target.stat().st_mode):
        raise _cannot_write(path, "not a regular file (a device, FIFO or socket)")
    folder = target.parent
    if not folder.is_dir() and not create_parents:
        raise _cannot_write(path, f"the folder '{printable(display_path(folder))}' does not exist",
                            help="create the folder first; gnc does not create folders")
    return target


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_atomic(path: str | os.PathLike, data: str | bytes, create_parents: bool = True) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename.

    Keeps the mode of an existing file (a new one gets ``0o666 & ~umask``) and writes through a
    symbolic link to its target.  ``create_parents=False`` refuses a missing folder (GN903)."""
    target = check_writable(path, create_parents)
    if create_parents:
        target.parent.mkdir(parents=True, exist_ok=True)
    try:
        mode = stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        mode = 0o666 & ~_umask()
    payload = data.encode("utf-8") if isinstance(data, str) else data
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise _cannot_write(path, exc.strerror or str(exc)) from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError):
            raise _cannot_write(path, exc.strerror or str(exc)) from None
        raise


def emit(text: str, out: str | None) -> None:
    """Print ``text`` to standard output, or write it to ``out`` atomically (``-`` is stdout)."""
    text = text if text.endswith("\n") else text + "\n"
    if out is None or out == "-":
        sys.stdout.write(text)
    else:
        write_atomic(out, text, create_parents=False)
