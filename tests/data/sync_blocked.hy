-- B declares `go` but does not offer it in Wait, so A can never take `go`: SAFE, with a
-- blocked-label warning; when B offers it everywhere, A reaches Done: the unsafe region is vacuous.
var x: clock;
automaton A
synclabs: go;
initially Idle & x = 0;
loc Idle: while x <= 10 wait {}
  when x >= 1 sync go goto Done;
loc Done: while True wait {}
end
automaton B
synclabs: go;
initially Wait;
loc Wait: while True wait {}
loc Ready: while True wait {}
  when True sync go goto Ready;
end
var init, bad: region;
init := loc[A] = Idle & loc[B] = Wait & x = 0;
bad := loc[A] = Done;
if empty(reach forward from init endreach & bad) then prints "safe"; endif;
