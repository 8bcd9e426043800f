-- gas_burner.hy -- the leaking gas burner, with the accumulated-leak property in its classic form.
-- Alur, Courcoubetis, Henzinger, Ho, "Hybrid automata: an algorithmic approach to the
-- specification and verification of hybrid systems" (1993), after the Duration Calculus
-- case study of Ravn, Rischel and Hansen: the burner leaks for at most 1 s at a time (clock x)
-- and does not leak again for at least 30 s.  y (a stopwatch) accumulates the leaking time,
-- t is the total time.  Property: whenever t >= 60, 20 y <= t (the burner leaks at most 1/20
-- of the time once a minute has passed).  Written by us from the paper's description.
--
-- EXPECTED: safe
-- GNC-ARGS: --max-states 300 --timeout 20
-- The literature proves the property (safe).  Plain forward reachability does not terminate
-- on this form: after k leaks the reachable (y, t) are 0 <= y <= k, t >= y + 30(k - 1), a new
-- polyhedron each cycle that no earlier one contains; HyTech needed the observer reformulation
-- of gas_burner_observer.hy, and gnc's exact fixpoint alone answers inconclusive.  gnc's first
-- phase (a widened convex hull per location, an over-approximation) finds the inductive
-- invariant 31 y <= t + 30, which gives 20 y <= t once t >= 60: a proof, so gnc answers safe.

var
  x, t: clock;
  y: stopwatch;

automaton burner
synclabs: ;
initially leaking & x = 0;

loc leaking: while x <= 1 wait {dy = 1}
  when True do {x' = 0} goto not_leaking;
loc not_leaking: while True wait {dy = 0}
  when x >= 30 do {x' = 0} goto leaking;
end

var init_reg, final_reg, reached: region;

init_reg := loc[burner] = leaking & x = 0 & y = 0 & t = 0;

final_reg := t >= 60 & 20y > t;

reached := reach forward from init_reg endreach;

if empty(reached & final_reg)
  then prints "the burner leaks at most 1/20 of the time after 60 s";
  else prints "property violated";
endif;
