-- A and B take `go` together; both reset the shared clock, one to 0 and one to 1: the joint
-- update is contradictory, so Done is unreachable (SAFE); `tick` moves both to Next (UNSAFE region Next).
var x: clock;
automaton A
synclabs: go, tick;
initially Idle & x = 0;
loc Idle: while x <= 5 wait {}
  when x >= 1 sync go do {x' = 0} goto Done;
  when x >= 2 sync tick goto Next;
loc Done: while True wait {}
loc Next: while True wait {}
end
automaton B
synclabs: go, tick;
initially W;
loc W: while True wait {}
  when True sync go do {x' = 1} goto W;
  when x <= 3 sync tick goto W2;
loc W2: while True wait {}
end
var init, bad1, bad2: region;
init := loc[A] = Idle & loc[B] = W & x = 0;
bad1 := loc[A] = Done;
bad2 := loc[A] = Next & loc[B] = W2 & x > 2;
if empty(reach forward from init endreach & (bad1 | bad2)) then prints "safe"; endif;
