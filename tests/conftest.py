"""Shared pytest options: ``--update-golden`` rewrites golden files instead of comparing."""


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite the golden files of golden tests with the current output")
