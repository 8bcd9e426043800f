var x: clock; y: analog;
automaton A
synclabs: ;
initially L0 & x = 0 & y = 0;
loc L0: while x <= 5 wait {dy in [1, 2]}
  when x >= 3 do {x' = 0} goto L1;
loc L1: while True wait {dy = -1}
end
var init, bad, r: region;
init := loc[A] = L0 & x = 0 & y = 0;
bad := loc[A] = L1 & y >= 9 & x >= 1;
r := reach forward from init endreach;
if empty(r & bad) then prints "safe"; else prints "unsafe"; endif;
