-- A clock reset on a loop: the path tree is infinite; the path engine stops at its bound.
var x: clock; n: discrete;
automaton A
synclabs: ;
initially L & x = 0 & n = 0;
loc L: while x <= 1 wait {}
  when x = 1 do {x' = 0, n' = n + 1} goto L;
end
var init, bad: region;
init := loc[A] = L & x = 0 & n = 0;
bad := loc[A] = L & n < 0;
if empty(reach forward from init endreach & bad) then prints "safe"; endif;
