"""Exit statuses shared by every ``gnc`` command (docs/cli.md: exit status)."""

OK = 0  #: success, or *safe*
UNSAFE = 1  #: a counterexample was found
INVALID = 2  #: invalid input or usage; diagnostics were printed
INCONCLUSIVE = 3  #: a bound stopped the search before a verdict
INTERNAL = 70  #: a bug in gnc (EX_SOFTWARE)
INTERRUPTED = 130  #: interrupted (SIGINT, Ctrl-C)
