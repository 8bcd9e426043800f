-- gas_burner_observer.hy -- the leaking gas burner with the accumulated-leak property checked
-- through an observer, in a form on which forward reachability terminates.
-- The burner of gas_burner.hy (Alur, Courcoubetis, Henzinger, Ho 1993): leaks at most 1 s,
-- at least 30 s between leaks.  Instead of y and t we track w = 20 y - t (rate 19 while
-- leaking, -1 otherwise) and an observer that measures the first 60 s with c (rate 1) and then
-- stops it; "t >= 60 implies 20 y <= t" is exactly "in late, w <= 0".  Each leak cycle lowers
-- the bound on w by at least 30 - 19 = 11, so the reachable set converges.
--
-- EXPECTED: safe
-- The literature's verdict (the property holds); the worst case is w = 20*3 - 63 = -3 at t = 63.

var
  x: clock;
  c, w: analog;

automaton burner
synclabs: ;
initially leaking & x = 0;

loc leaking: while x <= 1 wait {dw = 19}
  when True do {x' = 0} goto not_leaking;
loc not_leaking: while True wait {dw = -1}
  when x >= 30 do {x' = 0} goto leaking;
end

automaton observer
synclabs: ;
initially early & c = 0;

loc early: while c <= 60 wait {dc = 1}
  when c = 60 goto late;
loc late: while True wait {dc = 0}  -- stopped: only "t >= 60" matters
end

var init_reg, final_reg, reached: region;

init_reg := loc[burner] = leaking & x = 0 & w = 0 & loc[observer] = early & c = 0;

final_reg := loc[observer] = late & w > 0;

reached := reach forward from init_reg endreach;

if empty(reached & final_reg)
  then prints "the burner leaks at most 1/20 of the time after 60 s";
  else prints "property violated";
endif;
