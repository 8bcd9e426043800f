-- A clock reset on a loop: cyclic (the path engine alone cannot finish) but the reachable
-- set converges: SAFE (x never exceeds 1); auto hands it to the fixpoint engine.
var x: clock;
automaton A
synclabs: ;
initially L & x = 0;
loc L: while x <= 1 wait {}
  when x = 1 do {x' = 0} goto L;
end
var init, bad: region;
init := loc[A] = L & x = 0;
bad := loc[A] = L & x > 1;
if empty(reach forward from init endreach & bad) then prints "safe"; endif;
