"""gnc: a declarative language and compiler for goal networks (JPL Mission Data System).

The public surface is small: :mod:`gnc.cli` (the ``gnc`` command), :mod:`gnc.diagnostics`
(spans and error records), and the IR packages under :mod:`gnc.ir`.
"""

__version__ = "0.1.0"
