"""The reachability checker (``gnc check``) for the hybrid-automaton IR.

* :mod:`.paths` -- the path engine: symbolic forward reachability, one LP per path prefix;
* :mod:`.exact` -- exact rational LP (simplex over :class:`fractions.Fraction`) with certificates;
* :mod:`.result` -- verdicts, counterexamples, statistics and their JSON;
* :mod:`.vacuity` -- warnings about blocked labels, time-locks and vacuously unreachable regions;
* :mod:`.command` -- ``check_hytech(args)``, the command-line entry;
* ``fixpoint`` -- the second, independent engine (polyhedral fixpoint), imported lazily.
"""
