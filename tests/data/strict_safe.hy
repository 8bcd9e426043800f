-- Leaving L0 needs x > 2 (strict), so L1 is never entered with x <= 2: SAFE.
var x: clock;
automaton A
synclabs: ;
initially L0 & x = 0;
loc L0: while x <= 3 wait {}
  when x > 2 goto L1;
loc L1: while True wait {}
end
var init, bad, r: region;
init := loc[A] = L0 & x = 0;
bad := loc[A] = L1 & x <= 2;
r := reach forward from init endreach;
if empty(r & bad) then prints "safe"; endif;
