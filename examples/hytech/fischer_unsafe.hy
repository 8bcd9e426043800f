-- fischer_unsafe.hy -- Fischer's protocol with a = 2, b = 1.
-- Fischer's timed mutual-exclusion protocol (L. Lamport, "A fast mutual exclusion
-- algorithm", 1987, after M. Fischer; the standard benchmark of HyTech, UPPAAL and
-- PHAVer), two processes written by us: a process sees k = 0, within a time units sets
-- k to its id, then waits more than b time units and enters its critical section if k
-- still holds its id (else it retries).  Unsafe: both processes critical.
-- The literature's result: mutual exclusion holds iff a <= b (setting k always
-- completes before the other process re-reads it), and fails when a > b.
--
-- EXPECTED: unsafe
-- a = 2 > b = 1: p1 sets k = 1 and waits 1.5; p2, which saw k = 0 before, sets k = 2 only
-- at 2, so p1 is critical first and p2 follows after its own wait.

var
  x1, x2: clock;
  k: discrete;

automaton p1
synclabs: ;
initially idle;

loc idle: while True wait {}
  when k = 0 do {x1' = 0} goto request;
loc request: while x1 <= 2 wait {}
  when True do {x1' = 0, k' = 1} goto check;
loc check: while True wait {}
  when x1 > 1 & k = 1 goto critical;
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
loc request: while x2 <= 2 wait {}
  when True do {x2' = 0, k' = 2} goto check;
loc check: while True wait {}
  when x2 > 1 & k = 2 goto critical;
  when k = 0 goto idle;
  when k = 1 goto idle;
loc critical: while True wait {}
  when True do {k' = 0} goto idle;
end

var init_reg, final_reg, reached: region;

init_reg := loc[p1] = idle & loc[p2] = idle & k = 0;

final_reg := loc[p1] = critical & loc[p2] = critical;

reached := reach forward from init_reg endreach;

if empty(reached & final_reg)
  then prints "mutual exclusion holds";
  else prints "mutual exclusion violated";
       print hide non_parameters in reached & final_reg endhide;
endif;
