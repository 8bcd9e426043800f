"""Source spans and diagnostics shared by every front end and pass of gnc.

A :class:`Diagnostic` is a plain record (code, severity, message, primary span,
notes) so that the same data can be rendered for a terminal, emitted as JSON or
fed to an editor.  Passes *collect* diagnostics in a :class:`DiagnosticBag` and
stop with :class:`GncError` only when they cannot go on; the CLI renders them
all and exits with status 2.

Rendering follows rustc/xDSL::

    mission.gn:12:21: error[GN102]: unknown state variable 'postion'
       12 |     goal A : achieve postion at c1
          |                      ^^^^^^^ did you mean 'position'?
    mission.gn:3:7: note: 'position' is defined here

Stable codes are grouped by range:

* ``GN0xx`` syntax of ``.gn`` files, ``GN1xx`` names, types and modules,
  ``GN2xx`` the paper's restrictions (Section IV), ``GN3xx`` lowering and
  target limits, ``GN9xx`` usage of the command line;
* ``HY0xx`` syntax of HyTech files, ``HY1xx`` their semantics;
* ``RT0xx`` runtime configuration (fault injections and the like).
"""

from __future__ import annotations

import os
import sys
import unicodedata
from dataclasses import dataclass, field
from typing import Iterable, Literal

Severity = Literal["error", "warning", "note"]


@dataclass(frozen=True, slots=True)
class Span:
    """A region of a source file; lines and columns are 1-based, ``end_col`` exclusive."""

    file: str
    line: int
    col: int
    end_line: int
    end_col: int

    @staticmethod
    def point(file: str, line: int, col: int) -> "Span":
        return Span(file, line, col, line, col + 1)

    @staticmethod
    def from_meta(file: str, meta) -> "Span | None":
        """Build a span from a lark ``Meta`` or ``Token`` (``None`` when it carries no position)."""
        if getattr(meta, "empty", False) or getattr(meta, "line", None) is None:
            return None
        return Span(file, meta.line, meta.column, meta.end_line, meta.end_column)

    def cover(self, other: "Span | None") -> "Span":
        """The smallest span holding both (same file assumed)."""
        if other is None or other.file != self.file:
            return self
        start = min((self.line, self.col), (other.line, other.col))
        end = max((self.end_line, self.end_col), (other.end_line, other.end_col))
        return Span(self.file, start[0], start[1], end[0], end[1])

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


@dataclass(frozen=True, slots=True)
class Note:
    message: str
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class Diagnostic:
    code: str
    message: str
    span: Span | None = None
    severity: Severity = "error"
    label: str | None = None
    notes: tuple[Note, ...] = ()
    help: str | None = None

    def to_json(self) -> dict:
        def span_json(span: Span | None):
            if span is None:
                return None
            return {
                "file": span.file,
                "line": span.line,
                "col": span.col,
                "end_line": span.end_line,
                "end_col": span.end_col,
            }

        return {
            "code": self.code,
            "severity": self.severity,
            "message": self.message,
            "span": span_json(self.span),
            "label": self.label,
            "notes": [{"message": n.message, "span": span_json(n.span)} for n in self.notes],
            "help": self.help,
        }

    def render(self, sources: "SourceMap | None" = None) -> str:
        sources = sources or SourceMap()
        out: list[str] = []
        where = f"{printable(str(self.span))}: " if self.span else "gnc: "
        out.append(f"{where}{self.severity}[{self.code}]: {printable(self.message)}")
        if self.span is not None:
            out.extend(_excerpt(sources, self.span, self.label))
        for note in self.notes:
            if note.span is not None:
                out.append(f"{printable(str(note.span))}: note: {printable(note.message)}")
                out.extend(_excerpt(sources, note.span, None))
            else:
                out.append(f"   = note: {printable(note.message)}")
        if self.help:
            out.append(f"   = help: {printable(self.help)}")
        return "\n".join(out)


#: Excerpts longer than this many display columns are cut to a window around the span.
EXCERPT_WIDTH = 160


def _unprintable(c: str) -> bool:
    """Control characters, line/paragraph separators and format characters (bidi overrides)."""
    return unicodedata.category(c) in ("Cc", "Cf", "Zl", "Zp", "Cs", "Co", "Cn") and c != "\t"


def _escape_char(c: str) -> str:
    code = ord(c)
    return f"\\x{code:02x}" if code < 0x100 else (f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}")


def printable(text: str) -> str:
    """``text`` with raw control characters escaped (``\\x1b``, ``\\u2028``), safe for a terminal."""
    if text.isprintable():
        return text
    return "".join(_escape_char(c) if (_unprintable(c) or c == "\t") else c for c in text)


def _display(raw: str) -> tuple[str, list[int]]:
    """The line as shown (tabs expanded to 4, control characters escaped) and, for every raw
    character index (and one past the end), its display column."""
    out: list[str] = []
    where: list[int] = []
    width = 0
    for c in raw:
        where.append(width)
        if c == "\t":
            piece = " " * (4 - width % 4)
        elif _unprintable(c):
            piece = _escape_char(c)
        else:
            piece = c
        out.append(piece)
        width += len(piece)
    where.append(width)
    return "".join(out), where


def _excerpt(sources: "SourceMap", span: Span, label: str | None) -> list[str]:
    raw = sources.line(span.file, span.line)
    if raw is None:
        return []
    text, where = _display(raw)
    gutter = len(str(span.line))
    # Columns count characters of the raw line; the caret follows the displayed text.
    first = min(max(span.col - 1, 0), len(raw))
    end_col = span.end_col if span.end_line == span.line else len(raw) + 1
    last = min(max(end_col - 1, first), len(raw))
    start, end = where[first], where[last]
    if len(text) > EXCERPT_WIDTH:  # a window around the span, marked with '...'
        left = max(0, start - EXCERPT_WIDTH // 4)
        right = min(len(text), left + EXCERPT_WIDTH)
        shown = ("..." if left else "") + text[left:right] + ("..." if right < len(text) else "")
        offset = (3 if left else 0) - left
        text = shown
        start, end = start + offset, min(end + offset, len(shown))
    caret = " " * start + "^" * max(1, end - start)
    if label:
        caret += " " + printable(label)
    return [f" {span.line} | {text}", f" {' ' * gutter} | {caret}"]


def source_lines(text: str) -> list[str]:
    """The lines of a source by gnc's one rule (the lexers' and ``gnc fmt``'s): a line ends at LF
    or CRLF, nothing else (form feed, U+2028, a lone CR ... are characters of the line)."""
    if text.startswith("\ufeff"):
        text = text[1:]
    lines = text.replace("\r\n", "\n").split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


class SourceMap:
    """The texts of the files a run read, so diagnostics can quote them."""

    def __init__(self) -> None:
        self._texts: dict[str, list[str]] = {}

    def add(self, file: str, text: str) -> None:
        self._texts[file] = source_lines(text)

    def line(self, file: str, line: int) -> str | None:
        lines = self._texts.get(file)
        if lines is None:
            try:
                if not os.path.isfile(file):  # never open a FIFO or a device to quote it
                    return None
                with open(file, encoding="utf-8", errors="replace", newline="") as handle:
                    lines = source_lines(handle.read())
            except OSError:
                return None
            self._texts[file] = lines
        if 1 <= line <= len(lines):
            return lines[line - 1]
        if line == len(lines) + 1:
            return ""
        return None


@dataclass
class DiagnosticBag:
    """Collects diagnostics of one run; ``raise_if_errors`` stops with :class:`GncError`."""

    items: list[Diagnostic] = field(default_factory=list)

    def add(self, diagnostic: Diagnostic) -> None:
        self.items.append(diagnostic)

    def error(self, code: str, message: str, span: Span | None = None, **kwargs) -> Diagnostic:
        diag = Diagnostic(code, message, span, "error", **kwargs)
        self.items.append(diag)
        return diag

    def warning(self, code: str, message: str, span: Span | None = None, **kwargs) -> Diagnostic:
        diag = Diagnostic(code, message, span, "warning", **kwargs)
        self.items.append(diag)
        return diag

    def extend(self, diagnostics: Iterable[Diagnostic]) -> None:
        self.items.extend(diagnostics)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "error"]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "warning"]

    @property
    def has_errors(self) -> bool:
        return any(d.severity == "error" for d in self.items)

    def raise_if_errors(self) -> None:
        if self.has_errors:
            raise GncError(sorted_diagnostics(self.items))


class GncError(Exception):
    """Invalid input: carries the diagnostics that explain it (exit status 2)."""

    def __init__(self, diagnostics: Diagnostic | Iterable[Diagnostic], sources: "SourceMap | None" = None):
        if isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        self.sources = sources  # the texts to quote (files are read from disk otherwise)
        super().__init__("; ".join(f"[{d.code}] {d.message}" for d in self.diagnostics))


def sorted_diagnostics(items: Iterable[Diagnostic]) -> list[Diagnostic]:
    """Source order (file, line, column); diagnostics without a span keep their order at the end."""
    items = list(items)
    with_span = [d for d in items if d.span is not None]
    without = [d for d in items if d.span is None]
    with_span.sort(key=lambda d: (d.span.file, d.span.line, d.span.col))
    return with_span + without


def render_all(diagnostics: Iterable[Diagnostic], sources: SourceMap | None = None) -> str:
    sources = sources or SourceMap()
    diagnostics = list(diagnostics)
    parts = [d.render(sources) for d in diagnostics]
    errors = sum(d.severity == "error" for d in diagnostics)
    if errors:
        parts.append(f"gnc: {errors} error{'s' if errors != 1 else ''} found")
    return "\n".join(parts)


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    """A 'did you mean' hint for a misspelt name, or ``None``."""
    import difflib  # (only for a misspelt name: 3 ms of every start otherwise)

    matches = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f"did you mean '{matches[0]}'?" if matches else None


def display_path(path: str | os.PathLike) -> str:
    """A path as diagnostics show it: relative to the working directory when below it."""
    path = os.fspath(path)
    try:
        rel = os.path.relpath(path)
    except ValueError:
        return path
    return path if rel.startswith("..") else rel


def report_diagnostics(exc: GncError, fmt: str = "text", sources: SourceMap | None = None) -> None:
    """Print the diagnostics of ``exc``: text on standard error, or ``{"diagnostics": [...]}`` JSON on
    standard output."""
    if fmt == "json":
        import json

        print(json.dumps({"diagnostics": [d.to_json() for d in exc.diagnostics]}, indent=2))
    else:
        print(render_all(exc.diagnostics, sources or exc.sources), file=sys.stderr)
