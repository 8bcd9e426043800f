var x: clock; a, b: parameter;
automaton A
synclabs: ;
initially L0 & x = 0;
loc L0: while x <= a wait {}
  when x >= 2 & x <= b goto L1;
loc L1: while True wait {}
end
var init, bad: region;
init := loc[A] = L0 & x = 0 & a >= 0 & b >= 0;
bad := loc[A] = L1;
print omit all locations hide non_parameters in reach forward from init endreach & bad endhide;
