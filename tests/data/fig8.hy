-- The paper's Fig. 8 (Braman, Murray, Wagner), as printed (the OCR's `s` restored to `&`),
-- with the declarations and the analysis section the excerpt leaves out.
var
  x, y, s: analog;
  alpha, beta: parameter;

automaton health
synclabs: Fair, Poor ;
initially GOOD & s=1;

loc GOOD: while s <= alpha wait {ds in [0, 1]}
  when s >= alpha sync Fair goto FAIR ;
loc FAIR: while s <= beta wait {ds in [0, 1]}
  when s >= beta sync Poor goto POOR ;
loc POOR: while s >= beta wait {ds = 0 }
  when True goto POOR ;
end

automaton goals
initially GetToC1 & x=0 & y=0 ;
synclabs: Fair, Poor ;

loc GetToC1: while x <= 6 wait {dx in [ 1/10, 1], dy=0 }
  when x>=6 & s>=alpha & s<beta goto GetToP2 ;
  when s < alpha & x >= 6 goto GetToP1 ;
  when True sync Poor goto Safing ;
loc GetToP1: while y <= 4 wait {dx=0, dy in [1/10, 1]}
  when y >= 4 & s < alpha & s < beta goto Success ;
  when True sync Fair goto Safing ;
loc GetToP2: while y >= -4 wait {dx=0, dy in [-1, -1/10]}
  when y <= -4 & s >= alpha & s < beta goto Success;
  when True sync Poor goto Safing ;
loc Success: while True wait {dx=0, dy =0 }
loc Safing: while True wait {dx=0, dy=0 }
end

var init_reg, unsafe_reg, reached: region;

init_reg := loc[goals] = GetToC1 & x = 0 & y = 0 & loc[health] = GOOD & s = 1;
unsafe_reg := loc[goals] = Safing & loc[health] = GOOD
            | loc[goals] = GetToC1 & loc[health] = POOR
            | loc[goals] = GetToP1 & ~loc[health] = GOOD
            | loc[goals] = GetToP2 & loc[health] = POOR;

reached := reach forward from init_reg endreach;

if empty(reached & unsafe_reg)
  then prints "No unsafe region is reachable";
  else prints "An unsafe region is reachable";
       print trace to unsafe_reg using reached;
endif;

print omit all locations hide non_parameters in reached & unsafe_reg endhide;
