# The paper's Table I and its computation times (fmincon, MATLAB, desktop PC): reference values
# shown beside mgmpc's results, never used to compute them. Fig. 2 shows the side only for
# standard_n10 (above), gran and proposed (below); the other rows' sides are inferred from their
# costs, which equal standard MPC's (the paper's pattern: standard rows and NUSH above, gran and
# proposed below).
source: "Bruedigam, Prader, Wollherr, Leibold, ACC 2021, Table I and Section V-C"
rows:
  standard_n10:     {cost: 5900.0, side: above, effort_pct: 100, solve_s: 0.27}
  standard_n13:     {cost: 5900.0, side: above, side_inferred: true}
  standard_n16:     {cost: 5900.0, side: above, side_inferred: true}
  standard_n8_dt04: {cost: 6000.0, side: above, side_inferred: true}
  nush:             {cost: 5900.0, side: above, side_inferred: true}
  gran:             {cost: 5600.0, side: below, effort_pct: 226}
  proposed:         {cost: 5600.0, side: below, effort_pct: 151, solve_s: 0.41}
