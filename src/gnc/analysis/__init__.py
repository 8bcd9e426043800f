"""The analysis of a loaded program, between the parser and the lowering.

* :mod:`.resolve` -- name resolution and type checking: surface AST -> goal-network IR;
* :mod:`.schedule` -- time points, their order (an STN), groups and tactic contexts;
* :mod:`.restrictions` -- the restrictions that make a network verifiable (the paper's Section IV);
* :mod:`.report` -- :class:`~.report.StaticReport`, what every later stage reads.

:func:`gnc.pipeline.analyse` runs them in that order.
"""
