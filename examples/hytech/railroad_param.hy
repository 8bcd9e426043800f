-- railroad_param.hy -- a railroad crossing with a parametric controller delay alpha.
-- The railroad gate controller of Alur, Henzinger and Ho ("Automatic symbolic
-- verification of embedded systems", IEEE TSE 1996; the HyTech STTT 1997 paper):
-- a train (distance x to the crossing), a gate (angle g, 90 = open, 0 = closed) and a
-- controller that answers app/exit with lower/raise within a delay (clock z).  Written
-- by us from the papers' description: the train approaches at [-50,-40] m/s while far
-- (x >= 1000), at [-50,-30] m/s while near, leaves at [30,50] m/s and after x = 100
-- returns to x = 5000; the gate moves at 9 degrees/s.  Unsafe: the train within 10 m of
-- the crossing (near or past) while the gate is not closed.
-- The literature's result: safe iff the controller delay is below 49/5 s (the train
-- needs at least 990/50 = 19.8 s from x = 1000 to x = 10, the gate 10 s to close).
--
-- EXPECTED: unsafe
-- UNSAFE-PARAMETERS: alpha >= 49/5
-- Unsafe exactly for alpha >= 49/5 (at alpha = 49/5 the gate reaches g = 0 at the instant
-- x = 10, still in location lowering).

var
  x, g: analog;
  z: clock;
  alpha: parameter;

automaton train
synclabs: app, exit;
initially far & x >= 1000;

loc far: while x >= 1000 wait {dx in [-50, -40]}
  when x = 1000 sync app goto near;
loc near: while x >= 0 wait {dx in [-50, -30]}
  when x = 0 goto past;
loc past: while x <= 100 wait {dx in [30, 50]}
  when x = 100 sync exit do {x' = 5000} goto far;
end

automaton gate
synclabs: lower, raise;
initially open & g = 90;

loc open: while g = 90 wait {dg = 0}
  when True sync lower goto lowering;
  when True sync raise goto open;
loc lowering: while g >= 0 wait {dg = -9}
  when g = 0 goto closed;
  when True sync lower goto lowering;
  when True sync raise goto raising;
loc closed: while g = 0 wait {dg = 0}
  when True sync lower goto closed;
  when True sync raise goto raising;
loc raising: while g <= 90 wait {dg = 9}
  when g = 90 goto open;
  when True sync raise goto raising;
  when True sync lower goto lowering;
end

automaton controller
synclabs: app, exit, lower, raise;
initially idle;

loc idle: while True wait {}
  when True sync app do {z' = 0} goto to_lower;
  when True sync exit do {z' = 0} goto to_raise;
loc to_lower: while z <= alpha wait {}
  when True sync lower goto idle;
loc to_raise: while z <= alpha wait {}
  when True sync raise goto idle;
  when True sync app do {z' = 0} goto to_lower;
end

var init_reg, final_reg, reached: region;

init_reg := loc[train] = far & x >= 1000 & loc[gate] = open & g = 90
          & loc[controller] = idle & alpha >= 0;

final_reg := loc[train] = near & x <= 10 & loc[gate] = open
           | loc[train] = near & x <= 10 & loc[gate] = lowering
           | loc[train] = near & x <= 10 & loc[gate] = raising
           | loc[train] = past & x <= 10 & loc[gate] = open
           | loc[train] = past & x <= 10 & loc[gate] = lowering
           | loc[train] = past & x <= 10 & loc[gate] = raising;

reached := reach forward from init_reg endreach;

if empty(reached & final_reg)
  then prints "safe";
  else prints "unsafe";
       print hide non_parameters in reached & final_reg endhide;
endif;
