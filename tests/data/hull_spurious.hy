-- Safe, but the convex hull of location L1 (y = 0 or y = 2) meets the unsafe y = 1: the exact
-- search decides, and the tuples Sink, Sink2 and Done, which cannot lead to L1, are irrelevant.
var x: clock; y: analog;
automaton a
synclabs: ;
initially L0 & x = 0 & y = 0;
loc L0: while x <= 3 wait {dy = 0}
  when x <= 1 do {y' = 0} goto L1;
  when x >= 2 do {y' = 2} goto L1;
  when x >= 1 & x <= 2 goto Sink;
loc L1: while x <= 5 wait {dy = 0}
  when x >= 4 goto Done;
loc Done: while True wait {dy = 0}
loc Sink: while x <= 4 wait {dy = 0}
  when x >= 3 do {x' = 0} goto Sink2;
loc Sink2: while x <= 1 wait {dy = 0}
  when x = 1 do {x' = 0} goto Sink2;
end
var init_reg, final_reg: region;
init_reg := loc[a] = L0 & x = 0 & y = 0;
final_reg := loc[a] = L1 & y = 1;
if empty(reach forward from init_reg endreach & final_reg) then prints "safe"; endif;
