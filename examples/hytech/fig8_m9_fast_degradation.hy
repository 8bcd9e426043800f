-- fig8_m9_fast_degradation.hy -- mutant of fig8_corrected.hy: health degrades ten times faster
-- (ds in [0, 10]).
--
-- Source: derived by us from the paper's Fig. 8 (Braman, Murray, Wagner, Section V.B);
-- the four unsafe regions are the paper's (see fig8.hy).
--
-- EXPECTED: safe
-- The fault responses do not depend on timing: every Fair/Poor that violates a running
-- goal still takes goals to Safing, however early it comes.

var
  x, y, s: analog;
  alpha, beta: parameter;

automaton health
synclabs: Fair, Poor;
initially GOOD & s = 1;

loc GOOD: while s <= alpha wait {ds in [0, 10]}
  when s >= alpha sync Fair goto FAIR;
loc FAIR: while s <= beta wait {ds in [0, 10]}
  when s >= beta sync Poor goto POOR;
loc POOR: while s >= beta wait {ds = 0}
  when True goto POOR;
end

automaton goals
synclabs: Fair, Poor;
initially GetToC1 & x = 0 & y = 0;

loc GetToC1: while x <= 6 wait {dx in [1/10, 1], dy = 0}
  when x >= 6 & s >= alpha & s < beta goto GetToP2;
  when s < alpha & x >= 6 goto GetToP1;
  when True sync Fair goto GetToC1;  -- GetToC1 needs health >= FAIR only
  when True sync Poor goto Safing;
loc GetToP1: while y <= 4 wait {dx = 0, dy in [1/10, 1]}
  when y >= 4 & s < alpha & s < beta goto Success;
  when True sync Fair goto Safing;
  when True sync Poor goto Safing;
loc GetToP2: while y >= -4 wait {dx = 0, dy in [-1, -1/10]}
  when y <= -4 & s >= alpha & s < beta goto Success;
  when True sync Fair goto GetToP2;  -- GetToP2 needs health >= FAIR only
  when True sync Poor goto Safing;
loc Success: while True wait {dx = 0, dy = 0}
  when True sync Fair goto Success;
  when True sync Poor goto Success;
loc Safing: while True wait {dx = 0, dy = 0}
  when True sync Fair goto Safing;
  when True sync Poor goto Safing;
end

var init_reg, final_reg, reached: region;

init_reg := loc[goals] = GetToC1 & x = 0 & y = 0 & loc[health] = GOOD & s = 1;

final_reg := loc[goals] = Safing & loc[health] = GOOD
           | loc[goals] = GetToC1 & loc[health] = POOR
           | loc[goals] = GetToP1 & loc[health] = FAIR
           | loc[goals] = GetToP1 & loc[health] = POOR
           | loc[goals] = GetToP2 & loc[health] = POOR;

reached := reach forward from init_reg endreach;

if empty(reached & final_reg)
  then prints "safe";
  else prints "unsafe for the parameters:";
       print hide non_parameters in reached & final_reg endhide;
endif;
