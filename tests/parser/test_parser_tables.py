"""The cached LALR tables (``gnc.parser.tables``) parse exactly as freshly built ones."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from lark import Lark

from gnc.parser import tables

ROOT = Path(__file__).resolve().parents[2]
GRAMMARS = {
    "goalnet": (dict(lexer="basic", strict=True, propagate_positions=True, maybe_placeholders=False),
                sorted((ROOT / "examples").glob("*.gn"))),
    "hytech": (dict(propagate_positions=True, maybe_placeholders=True),
               sorted((ROOT / "examples" / "hytech").glob("*.hy"))),
}


def _grammar(name: str) -> str:
    return resources.files("gnc.parser").joinpath(f"{name}.lark").read_text(encoding="utf-8")


def test_cached_tables_parse_like_fresh_ones(tmp_path, monkeypatch):
    monkeypatch.setenv("GNC_CACHE_DIR", str(tmp_path / "cache"))
    for name, (options, files) in GRAMMARS.items():
        grammar = _grammar(name)
        fresh = Lark(grammar, parser="lalr", **options)
        first = tables.lalr(name, grammar, **options)  # builds and writes the cache
        path = tables.cache_file(name, grammar, dict(options, parser="lalr"))
        assert path is not None and path.is_file()
        second = tables.lalr(name, grammar, **options)  # reads it
        assert files
        for f in files:
            text = f.read_text(encoding="utf-8")
            assert first.parse(text) == fresh.parse(text) == second.parse(text), f.name
    assert (tmp_path / "cache").stat().st_mode & 0o777 == 0o700


def test_the_key_changes_with_the_grammar(tmp_path, monkeypatch):
    monkeypatch.setenv("GNC_CACHE_DIR", str(tmp_path))
    a = tables.cache_file("g", "start: \"a\"\n", {"parser": "lalr"})
    b = tables.cache_file("g", "start: \"b\"\n", {"parser": "lalr"})
    assert a != b
    # a stale file under the right name is not used: lark checks the digest inside
    a.write_bytes(b"0" * 64 + b"\n")
    assert tables.lalr("g", "start: \"a\"\n").parse("a") is not None


def test_an_unusable_cache_directory_falls_back_silently(tmp_path, monkeypatch, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("GNC_CACHE_DIR", str(blocker / "sub"))
    assert tables.cache_dir() is None
    grammar = _grammar("hytech")
    parser = tables.lalr("hytech", grammar, propagate_positions=True, maybe_placeholders=True)
    text = (ROOT / "examples" / "hytech" / "fig8.hy").read_text(encoding="utf-8")
    assert parser.parse(text) is not None
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
