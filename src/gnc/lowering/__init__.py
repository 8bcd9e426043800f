"""From the analysed goal network towards the targets: the goal semantics (:mod:`.elaboration`) and the
lowering to linear hybrid automata (:mod:`.automata`)."""
