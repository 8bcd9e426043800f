"""The IRs: the goal network (:mod:`gnc.ir.goalnet`) and linear hybrid automata (:mod:`gnc.ir.automaton`)."""
