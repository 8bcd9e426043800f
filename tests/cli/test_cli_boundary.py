"""The CLI's error boundary: diagnostics exit 2, bugs exit 70 without a traceback."""

import pytest

from gnc import cli, exit_codes


def test_internal_error_is_reported_without_traceback(monkeypatch, capsys, tmp_path):
    def boom(args):
        raise RuntimeError("kaboom")

    monkeypatch.setitem(cli.COMMANDS, "fmt", "tests_boom:boom")
    monkeypatch.setattr(cli, "_resolve", lambda ref: boom)
    src = tmp_path / "m.gn"
    src.write_text("site a = (1, 2)\n")
    assert cli.main(["fmt", str(src)]) == exit_codes.INTERNAL
    err = capsys.readouterr().err
    assert "internal error: RuntimeError: kaboom" in err
    assert "Traceback" not in err
    assert cli.main(["--debug", "fmt", str(src)]) == exit_codes.INTERNAL
    assert "Traceback" in capsys.readouterr().err


def test_usage_errors_exit_2(capsys):
    assert cli.main(["compile"]) == exit_codes.INVALID
    assert cli.main(["nonsense"]) == exit_codes.INVALID
    assert cli.main(["--help"]) == exit_codes.OK


def test_syntax_errors_all_reported_with_caret(tmp_path, capsys):
    src = tmp_path / "bad.gn"
    src.write_text("site a = (1, 2\ngoal G : achieve position at a withn 3\n")
    assert cli.main(["check", str(src), "--static"]) == exit_codes.INVALID
    err = capsys.readouterr().err
    assert "bad.gn:1:15: error[GN002]: unfinished declaration before 'goal' (line 2)" in err
    assert "error[GN002]: unexpected name 'withn'" in err
    assert " 2 | goal G : achieve position at a withn 3" in err
    assert "gnc: 2 errors found" in err


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_no_partial_output_file(tmp_path, fmt):
    src = tmp_path / "bad.gn"
    src.write_text("goal G : achieve nowhere at (1, 2)\n")
    out = tmp_path / "out.txt"
    assert cli.main(["compile", str(src), "--target", "ir", "-o", str(out), "--format", fmt]) == exit_codes.INVALID
    assert not out.exists()
