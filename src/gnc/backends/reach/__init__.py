"""The reachability checker for the hybrid-automaton IR (the command is :mod:`gnc.commands.check`).

* :mod:`.paths` -- the path engine: symbolic forward reachability, one LP per path prefix;
* :mod:`.exact` -- exact rational LP (simplex over :class:`fractions.Fraction`) with certificates;
* :mod:`.result` -- verdicts, counterexamples, statistics and their JSON;
* :mod:`.vacuity` -- warnings about blocked labels, time-locks and vacuously unreachable regions;
* :mod:`.policy` -- the one engine policy and the command's budget;
* :mod:`.guards` -- the rules that refuse or weaken a trivial answer (no run, no unsafe region,
  no goals, a time-lock);
* ``fixpoint`` -- the second, independent engine (polyhedral fixpoint), imported lazily.
"""
