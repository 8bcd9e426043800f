-- fig8_m7_missing_fault_response_fig8.hy -- mutant of fig8.hy (as printed, blocking labels): the same missing fault
-- response as m1 -- GetToP2's Poor -> Safing edge removed.
--
-- Source: derived by us from the paper's Fig. 8 (Braman, Murray, Wagner, Section V.B);
-- the four unsafe regions are the paper's (see fig8.hy).
--
-- EXPECTED: safe
-- Vacuously: goals still declares Poor but offers it nowhere in GetToP2 (nor Fair in
-- GetToC1/GetToP2), so health never degrades there.  This is the paper's blind spot that
-- fig8_corrected.hy and m1 expose; gnc must warn that the label is blocked.

var
  x, y, s: analog;
  alpha, beta: parameter;

automaton health
synclabs: Fair, Poor;
initially GOOD & s = 1;

loc GOOD: while s <= alpha wait {ds in [0, 1]}
  when s >= alpha sync Fair goto FAIR;
loc FAIR: while s <= beta wait {ds in [0, 1]}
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
  when True sync Poor goto Safing;
loc GetToP1: while y <= 4 wait {dx = 0, dy in [1/10, 1]}
  when y >= 4 & s < alpha & s < beta goto Success;
  when True sync Fair goto Safing;
loc GetToP2: while y >= -4 wait {dx = 0, dy in [-1, -1/10]}
  when y <= -4 & s >= alpha & s < beta goto Success;
loc Success: while True wait {dx = 0, dy = 0}
loc Safing: while True wait {dx = 0, dy = 0}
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
