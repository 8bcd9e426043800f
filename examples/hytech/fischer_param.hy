-- fischer_param.hy -- Fischer's protocol with parametric delays a and b.
-- Fischer's timed mutual-exclusion protocol (L. Lamport, "A fast mutual exclusion
-- algorithm", 1987, after M. Fischer; the standard benchmark of HyTech, UPPAAL and
-- PHAVer), two processes written by us: a process sees k = 0, within a time units sets
-- k to its id, then waits more than b time units and enters its critical section if k
-- still holds its id (else it retries).  Unsafe: both processes critical.
-- The literature's result: mutual exclusion holds iff a <= b (setting k always
-- completes before the other process re-reads it), and fails when a > b.
--
-- EXPECTED: unsafe
-- UNSAFE-PARAMETERS: a > b & b >= 0
-- Unsafe exactly for a > b (the initial region asks a, b >= 0).

var
  x1, x2: clock;
  k: discrete;
  a, b: parameter;

automaton p1
synclabs: ;
initially idle;

loc idle: while True wait {}
  when k = 0 do {x1' = 0} goto request;
loc request: while x1 <= a wait {}
  when True do {x1' = 0, k' = 1} goto check;
loc check: while True wait {}
  when x1 > b & k = 1 goto critical;
  when k = 0 goto idle;
  when k = 2 goto idle;
loc critical: while True wait {}
  when True do {k' = 0} goto idle;
end

automaton p2
synclabs: ;
initially idle;

loc idle: while True wait {}
  when k = 0 do {x2' = 0} goto request;
loc request: while x2 <= a wait {}
  when True do {x2' = 0, k' = 2} goto check;
loc check: while True wait {}
  when x2 > b & k = 2 goto critical;
  when k = 0 goto idle;
  when k = 1 goto idle;
loc critical: while True wait {}
  when True do {k' = 0} goto idle;
end

var init_reg, final_reg, reached: region;

init_reg := loc[p1] = idle & loc[p2] = idle & k = 0 & a >= 0 & b >= 0;

final_reg := loc[p1] = critical & loc[p2] = critical;

reached := reach forward from init_reg endreach;

if empty(reached & final_reg)
  then prints "mutual exclusion holds";
  else prints "mutual exclusion violated";
       print hide non_parameters in reached & final_reg endhide;
endif;
