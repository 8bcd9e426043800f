-- fig8.hy -- the paper's Fig. 8: the position (goals) and system-health automata of the
-- rover mission, with the four unsafe regions of Section V.B.
--
-- Source: Braman, Murray, Wagner, "Safety Verification of a Fault Tolerant Reconfigurable
-- Autonomous Goal-Based Robotic Control System", Section V.B and Fig. 8.  The automata are
-- transcribed as printed (the OCR'd "s" between atoms is "&"); the paper prints only an
-- excerpt, so the var declarations and the analysis section are ours, built from the text:
-- initially GetToC1 with x = y = 0 and health GOOD with s = 1; unsafe regions
--   1: goals in Safing  & health GOOD        (safing that no fault justified)
--   2: goals in GetToC1 & health POOR
--   3: goals in GetToP1 & health not GOOD    (FAIR or POOR)
--   4: goals in GetToP2 & health POOR
--
-- EXPECTED: safe
-- The paper: "there are no values of alpha or beta that would cause the system to go into
-- any of the unsafe regions".  Partly vacuously: goals declares Fair and Poor but offers
-- Fair only in GetToP1 and Poor only in GetToC1 and GetToP2, so under HyTech's semantics
-- health cannot leave GOOD while goals is in GetToC1 or GetToP2 (nor in Success/Safing),
-- and regions 2 and 4 are unreachable for that reason alone (see fig8_corrected.hy).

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
  when True sync Poor goto Safing;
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
  then prints "safe: no alpha, beta reach an unsafe region";
  else prints "unsafe for the parameters:";
       print hide non_parameters in reached & final_reg endhide;
endif;
