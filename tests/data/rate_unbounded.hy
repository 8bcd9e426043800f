-- dx >= 1 has no upper bound, but x can only grow while time passes: x >= 100 at c = 0 is
-- impossible (SAFE); a naive t >= 0 encoding (d >= 0*t at t = 0) would call it reachable.
var x: analog; c: clock;
automaton A
synclabs: ;
initially L0 & x = 0 & c = 0;
loc L0: while True wait {dx >= 1}
end
var init, bad: region;
init := loc[A] = L0 & x = 0 & c = 0;
bad := loc[A] = L0 & x >= 100 & c <= 0;
if empty(reach forward from init endreach & bad) then prints "safe"; endif;
