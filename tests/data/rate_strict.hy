-- dx in (0, 1]: after one time unit x > 0, so (x <= 0 & c >= 1) is unreachable: SAFE.
var x: analog; c: clock;
automaton A
synclabs: ;
initially L0 & x = 0 & c = 0;
loc L0: while True wait {dx in (0, 1]}
end
var init, bad: region;
init := loc[A] = L0 & x = 0 & c = 0;
bad := loc[A] = L0 & x <= 0 & c >= 1;
if empty(reach forward from init endreach & bad) then prints "safe"; endif;
