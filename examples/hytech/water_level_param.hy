-- water_level_param.hy -- the water-level monitor with a parametric switching delay d.
-- The water-level monitor of Alur, Courcoubetis, Halbwachs, Henzinger, Ho, Nicollin,
-- Olivero, Sifakis, Yovine, "The algorithmic analysis of hybrid systems" (TCS 1995):
-- the level y rises at 1 cm/s with the pump off and falls at 2 cm/s with it on; the
-- monitor switches the pump on at y = 10 and off at y = 5, each switch taking effect
-- after a delay (clock x).  Written by us from the paper's description.
-- The literature's result: with a 2 s delay the level stays within [1, 12].
--
-- EXPECTED: unsafe
-- UNSAFE-PARAMETERS: d > 2
-- The level leaves [1, 12] exactly when d > 2 (peak 10 + d, low 5 - 2d).

var
  x: clock;
  y: analog;
  d: parameter;

automaton monitor
synclabs: ;
initially l0 & y = 1;

loc l0: while y <= 10 wait {dy = 1}
  when y = 10 do {x' = 0} goto l1;
loc l1: while x <= d wait {dy = 1}
  when x = d goto l2;
loc l2: while y >= 5 wait {dy = -2}
  when y = 5 do {x' = 0} goto l3;
loc l3: while x <= d wait {dy = -2}
  when x = d goto l0;
end

var init_reg, final_reg, reached: region;

init_reg := loc[monitor] = l0 & x = 0 & y = 1 & d >= 0;

final_reg := y < 1 | y > 12;

reached := reach forward from init_reg endreach;

if empty(reached & final_reg)
  then prints "the level stays in range";
  else prints "the level leaves its range";
       print hide non_parameters in reached & final_reg endhide;
endif;
