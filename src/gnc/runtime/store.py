"""The campaign results store: a folder that survives interruptions (``gnc campaign --out DIR``).

Layout
------
``DIR/manifest.json``
    What the campaign is: ``{"format": "gnc-campaign/1", "mission": {"file", "sha256"},
    "gnc_version", "seed", "seeds", "options", "created"}``.  ``--resume`` continues a folder only
    when the mission's hash, the gnc version and the options are the same.
``DIR/cases/<key>.json``
    One file per finished case, written the moment its run ends (through a temporary file and a
    rename, so a file is either whole or absent): ``{"key", "case": {"injections", "seed"},
    "row"}``.  The key is :func:`gnc.runtime.campaign.case_key` (a hash of the injections and the
    seed).  These files are the store's truth: an interrupted campaign keeps every one of them.
``DIR/rows.parquet``
    The campaign table (one row per case, flat columns; lists joined: ``locations`` by `` > ``,
    ``injections`` by ``;``), rewritten atomically whenever a campaign on the folder ends or is
    interrupted.  Without pyarrow (the optional ``parquet`` extra) the same table is written as
    ``DIR/rows.csv`` and a note says how to get Parquet.
``DIR/.lock``
    An exclusive ``fcntl.flock`` held while a campaign writes the folder: a second campaign on
    the same folder is refused (``RT031``), never interleaved.  The kernel releases the lock when
    the process dies, however it dies.

Diagnostics: ``RT030`` the folder cannot be used (not a directory, not writable, a manifest that
is not JSON), ``RT031`` another campaign holds the folder, ``RT032`` the folder holds results and
``--resume`` was not given, ``RT033`` ``--resume`` of a folder made for another mission, gnc
version or options.
"""

from __future__ import annotations

import csv
import datetime
import hashlib
import io
import json
import os
from collections.abc import Iterable
from pathlib import Path

from gnc.diagnostics import Diagnostic, GncError
from gnc.output import write_atomic
from gnc.runtime.campaign import Case, Row, flatten, jsonable

__all__ = ["FORMAT", "Store", "file_sha256", "have_pyarrow", "read_table"]

FORMAT = "gnc-campaign/1"


def file_sha256(path: str | os.PathLike) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def have_pyarrow() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def _err(code: str, message: str, help: str | None = None) -> GncError:
    return GncError(Diagnostic(code, message, help=help))


class Store:
    """An open results folder (use as a context manager: it holds the folder's lock).

    Parameters
    ----------
    path : path-like
        The folder (created if missing).
    manifest : dict
        This campaign's manifest (``mission``, ``gnc_version``, ``seed``, ``seeds``, ``options``).
    resume : bool
        Continue a folder that holds results of the same campaign.
    """

    def __init__(self, path: str | os.PathLike, manifest: dict, resume: bool = False) -> None:
        self.path = Path(path)
        self.manifest = {"format": FORMAT, **manifest}
        self.resume = resume
        self.rows: dict[str, Row] = {}
        self._lock_fd: int | None = None
        self.notes: list[str] = []

    # -------------------------------------------------------------------- open / close

    def __enter__(self) -> Store:
        self.open()
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()

    def open(self) -> None:
        if self.path.exists() and not self.path.is_dir():
            raise _err("RT030", f"--out {str(self.path)!r} exists and is not a directory")
        try:
            (self.path / "cases").mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise _err("RT030", f"cannot use {str(self.path)!r} as a results folder: {exc.strerror}") from None
        import fcntl

        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            holder = ""
            try:
                holder = (self.path / ".lock").read_text().strip()
            except OSError:
                pass
            raise _err("RT031", f"another campaign is writing {str(self.path)!r}"
                       + (f" (pid {holder})" if holder else ""),
                       help="wait for it to finish, or choose another --out folder") from None
        self._lock_fd = fd
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        try:
            self._load()
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # releases the flock
            self._lock_fd = None

    def _load(self) -> None:
        man_path = self.path / "manifest.json"
        cases = sorted((self.path / "cases").glob("*.json"))
        old = None
        if man_path.exists():
            try:
                old = json.loads(man_path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise _err("RT030", f"{str(man_path)!r} is not a campaign manifest: {exc}") from None
        if (old is not None or cases) and not self.resume:
            raise _err("RT032", f"{str(self.path)!r} already holds campaign results ({len(cases)} cases)",
                       help="add --resume to run only the missing cases, or choose another --out folder")
        if old is not None:
            diff = [k for k in ("format", "mission", "gnc_version", "options")
                    if _norm(old.get(k)) != _norm(self.manifest.get(k))]
            if diff:
                detail = "; ".join(_difference(k, old.get(k), self.manifest.get(k)) for k in diff)
                raise _err("RT033", f"--resume: {str(self.path)!r} holds another campaign ({detail})",
                           help="resume it with the same mission and options, or choose another --out folder")
            self.manifest["created"] = old.get("created")
        if self.manifest.get("created") is None:
            self.manifest["created"] = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
        write_atomic(man_path, json.dumps(self.manifest, indent=2, sort_keys=True) + "\n")
        for path in cases:
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
                self.rows[data["key"]] = Row.from_json(data["row"])
            except (OSError, ValueError, KeyError, TypeError):
                self.notes.append(f"ignored unreadable case file {path.name} (it will be run again)")

    # -------------------------------------------------------------------- rows

    def get(self, key: str) -> Row | None:
        return self.rows.get(key)

    def put(self, key: str, case: Case, row: Row) -> None:
        """Keep ``row`` (atomically, before returning)."""
        data = {"key": key,
                "case": {"injections": [jsonable(_asdict(i)) for i in case.injections], "seed": row.seed},
                "row": row.to_json()}
        write_atomic(self.path / "cases" / f"{key}.json", json.dumps(data, sort_keys=True) + "\n")
        self.rows[key] = row

    def write_table(self, rows: Iterable[Row] | None = None) -> Path:
        """Write the table of ``rows`` (default: every row in the store) and return its path."""
        rows = list(self.rows.values()) if rows is None else list(rows)
        records = flatten(rows)
        if have_pyarrow():
            path = self.path / "rows.parquet"
            write_atomic(path, _parquet_bytes(records))
            stale = self.path / "rows.csv"
        else:
            path = self.path / "rows.csv"
            write_atomic(path, _csv_text(records))
            stale = self.path / "rows.parquet"
            self.notes.append(f"pyarrow is not installed: wrote {path.name} instead of rows.parquet "
                              "(pip install 'gnc[parquet]' for Parquet)")
        if stale.exists():
            stale.unlink()
        return path


def _asdict(obj) -> dict:
    import dataclasses

    return dataclasses.asdict(obj)


def _norm(value):
    return json.loads(json.dumps(value, sort_keys=True)) if value is not None else None


def _difference(key: str, old, new) -> str:
    if isinstance(old, dict) and isinstance(new, dict):
        keys = sorted(k for k in set(old) | set(new) if _norm(old.get(k)) != _norm(new.get(k)))
        return ", ".join(f"{key}.{k}: {json.dumps(old.get(k))} there, {json.dumps(new.get(k))} here" for k in keys)
    return f"{key}: {json.dumps(old)} there, {json.dumps(new)} here"


_COLUMNS = ("sensor", "mode", "t", "seed", "injections", "outcome", "label", "site", "safed_by", "t_fail",
            "corridor_ok", "t_detect", "latency", "false_alarms", "injected_in", "reached", "locations", "t_end", "wall_time")


def _parquet_bytes(records: list[dict]) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = {"t": pa.float64(), "t_fail": pa.float64(), "t_detect": pa.float64(), "latency": pa.float64(),
             "t_end": pa.float64(), "wall_time": pa.float64(), "reached": pa.float64(), "seed": pa.int64(), "false_alarms": pa.int64(),
             "corridor_ok": pa.bool_()}
    schema = pa.schema([(c, types.get(c, pa.string())) for c in _COLUMNS])
    table = pa.table({c: [r.get(c) for r in records] for c in _COLUMNS}, schema=schema)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes()


def _csv_text(records: list[dict]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(_COLUMNS)
    for r in records:
        writer.writerow(["" if r.get(c) is None else r.get(c) for c in _COLUMNS])
    return buf.getvalue()


def read_table(path: str | os.PathLike) -> list[dict]:
    """The records of a store's ``rows.parquet`` (or ``rows.csv``)."""
    path = Path(path)
    if path.is_dir():
        path = path / "rows.parquet" if (path / "rows.parquet").exists() else path / "rows.csv"
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        return pq.read_table(path).to_pylist()
    with path.open(encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))
