"""The plain install (`pip install .`) is the whole checker; a missing extra is a hint, not a crash.

Through the CLI entry point: a package made unimportable (``sys.modules[name] = None``) must give
``error[GN910]`` naming the extra or the reinstall, exit 2, and no output file.
"""

from __future__ import annotations

import importlib.util
import sys
import tomllib
from pathlib import Path

import pytest

from gnc.cli import main

ROOT = Path(__file__).resolve().parents[2]
FIG8 = ROOT / "examples" / "hytech" / "fig8.hy"
CYCLIC = ROOT / "tests" / "data" / "cyclic_clock.hy"


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_pplpy_and_gmpy2_are_core_dependencies_and_the_license_is_gpl3():
    project = _pyproject()["project"]
    core = " ".join(project["dependencies"])
    assert "pplpy" in core and "gmpy2" in core
    assert project["license"] == "GPL-3.0-or-later"
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert "GNU GENERAL PUBLIC LICENSE" in text and "Version 3, 29 June 2007" in text
    assert "END OF TERMS AND CONDITIONS" in text
    assert "GPL-3.0-or-later" in (ROOT / "README.md").read_text(encoding="utf-8")


def test_every_optional_package_is_declared_in_an_extra():
    from gnc.optional import PACKAGES

    extras = _pyproject()["project"]["optional-dependencies"]
    for top, pkg in PACKAGES.items():
        if pkg.extra is not None:
            assert pkg.extra in extras, top
            assert any(d.startswith(pkg.distribution.split("[")[0]) for d in extras[pkg.extra]), top


def _hide(monkeypatch, *names):
    for name in names:
        for mod in [m for m in sys.modules if m == name or m.startswith(name + ".")]:
            monkeypatch.delitem(sys.modules, mod)
        monkeypatch.setitem(sys.modules, name, None)  # `import name` now raises ImportError


def test_parquet_trace_without_pyarrow_is_a_diagnostic_before_the_flight(monkeypatch, tmp_path, capsys):
    _hide(monkeypatch, "pyarrow")
    out = tmp_path / "trace.parquet"
    code = main(["run", str(ROOT / "examples" / "two_sites.gn"), "--trace", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "error[GN910]" in err and "pyarrow" in err and "gnc[parquet]" in err
    assert "internal error" not in err and "Traceback" not in err
    assert not out.exists()


def test_parquet_trace_json_diagnostic(monkeypatch, tmp_path, capsys):
    import json

    _hide(monkeypatch, "pyarrow")
    code = main(["run", str(ROOT / "examples" / "two_sites.gn"), "--trace", str(tmp_path / "t.pq"),
                 "--format", "json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 2 and data["diagnostics"][0]["code"] == "GN910"


@pytest.mark.parametrize("engine", ["fixpoint", "both", "auto"])
def test_missing_pplpy_is_a_diagnostic_for_every_engine_that_needs_it(monkeypatch, capsys, engine):
    _hide(monkeypatch, "ppl")
    code = main(["check", str(CYCLIC), "--engine", engine])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "error[GN910]" in err and "pplpy" in err and "internal error" not in err


def test_a_forgotten_require_is_still_a_diagnostic(monkeypatch, capsys):
    """The generic net: an ImportError of a listed package anywhere in a command is GN910."""
    import gnc.commands.check as check

    def boom(args):
        import ppl_missing_submodule  # noqa: F401  (not a listed package: a bug)

    monkeypatch.setattr(check, "run", boom)
    assert main(["check", str(FIG8)]) == 70
    capsys.readouterr()

    def broken(args):
        raise ModuleNotFoundError("No module named 'gmpy2'", name="gmpy2")

    monkeypatch.setattr(check, "run", broken)
    code = main(["check", str(FIG8)])
    err = capsys.readouterr().err
    assert code == 2 and "error[GN910]" in err and "gmpy2" in err and "--force-reinstall" in err


def test_a_broken_package_says_it_is_installed_but_broken():
    from gnc.optional import missing

    diag = missing("ppl", "the fixpoint engine", ModuleNotFoundError("No module named 'gmpy2'", name="gmpy2"))
    text = diag.diagnostics[0].message
    assert "installed but cannot be imported" in text and "gmpy2" in text


def _check_examples():
    spec = importlib.util.spec_from_file_location("check_examples", ROOT / ".ci" / "check_examples.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["check_examples"] = module
    spec.loader.exec_module(module)
    return module


def test_every_shipped_example_documents_its_verdict_in_one_place():
    mod = _check_examples()
    exps = mod.expectations()
    paths = {e.path for e in exps}
    assert {p for p in (ROOT / "examples").glob("*.gn")} <= paths
    assert {p for p in (ROOT / "examples" / "hytech").glob("*.hy")} <= paths
    assert all(e.verdict in ("safe", "unsafe", "inconclusive") for e in exps)
    # CI runs this very file on the plain install
    assert ".ci/check_examples.py .venv-plain/bin/gnc" in (ROOT / ".ci" / "run").read_text()
    assert ".venv-plain/bin/pip install -q .\n" in (ROOT / ".ci" / "run").read_text()


@pytest.mark.parametrize("path", sorted((ROOT / "examples").glob("*.gn")), ids=lambda p: p.name)
def test_gn_example_gets_its_documented_verdict(path, capsys):
    """Its JSON answer is also validated against docs/check-output.schema.json."""
    import json

    exp = _check_examples().expectation(path)
    code = main(["check", str(path), *exp.args, "--format", "json"])
    out = capsys.readouterr()
    assert code == {"safe": 0, "unsafe": 1, "inconclusive": 3}[exp.verdict], out.out[-2000:] + out.err[-2000:]
    data = json.loads(out.out)
    assert data["verdict"] == exp.verdict and data["kind"] == "goal-network"
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((ROOT / "docs" / "check-output.schema.json").read_text(encoding="utf-8"))
    jsonschema.Draft202012Validator(schema).validate(data)
