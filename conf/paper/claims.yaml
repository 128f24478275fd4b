# The paper's claims (Brüdigam, Prader, Wollherr, Leibold, ACC 2021): every claim of the abstract,
# Sections IV (Discussion) and V (Simulation Study) and the conclusion that a simulation can
# decide, each with the sentences it rests on (quoted; LaTeX math written out in plain text),
# what would confirm and what would refute it, the quantities that decide it, and how
# (`decide`, evaluated by mgmpc/report/sweep/verdict.py). The paper's numbers are not repeated
# here: a claim that compares with one reads it from conf/paper/table1.yaml.
#
# `decide.kind` (verdict.py, KINDS):
#   side              every row of `rows` passes the circle on `side`
#   decision          every row's plans see the other obstacle (the ellipse) `order` ("before" or
#                     "after") they keep the closed loop's final side
#   cost_below        V* of every row of `rows` below V* of `than`
#   cost_equal        |V*(rows[0]) - V*(rows[1])| <= `tolerance`
#   paper_cost        |V* - the paper's V*| <= `tolerance` for every row of `rows`
#   cheaper_path      among `rows`, every loop passing below has a lower V* than every loop
#                     passing above
#   reached           every row of `rows` ends within the scenario's reach tolerance of the target
#   fewer_vars        n_vars(rows[0]) < n_vars(`than`), and (`same_horizon`) both cover one time
#   always_feasible   after every successful solve, the next OCP of every row is feasible (exact,
#                     Gurobi); a feasibility guarantee: the data can refute it, not prove it
#   infeasible_once   some row meets a next OCP that is certified infeasible; a claim that a
#                     guarantee is missing: confirmed by a counterexample, undecided without one
#   effort_below      effort of rows[0] over `than` below 1 (the 95 % interval's upper end < 1)
#   effort_lowest     effort of every other row of Table I over `than` above 1 (interval > 1)
# `headline`: the solver class whose cell under the default reading is the first screen's
# deciding figure (local: IPOPT with the default guess; global: every OCP solved to its certified
# global optimum; fmincon_like SS / MS: the fmincon-class stand-in, single / multiple shooting).
# `readings: circle_only` restricts a claim to that scenario; every other claim is evaluated
# under every reading of the text (conf/reading/, and the proposed row's tail as 6 x 0.4 s).

claims:
  - id: standard_above
    claim: the standard MPC (N = 10) passes the circle above, the longer path
    quotes:
      - {section: V-C, text: "As the center of the circular obstacle is set slightly below y = 0, the standard MPC controller moves the robot towards the top."}
      - {section: Fig. 2, text: "the standard MPC controller (red) chooses a longer path due to the shorter horizon"}
    confirm: standard_n10's closed loop passes above
    refute: it passes below
    quantities: [side, V*]
    decide: {kind: side, rows: [standard_n10], side: above}
    headline: global

  - id: standard_detects_late
    claim: the standard MPC sees the ellipse only after it has settled on its path
    quotes:
      - {section: V-C, text: "However, due to the short horizon the ellipsoidal obstacle is only detected later. As the cost would be larger to change the path, the robot continues the longer path."}
    confirm: standard_n10's plans keep passing above from a step before the first plan that reaches the ellipse
    refute: its plans reach the ellipse before they settle on a side
    quantities: [detection step, commitment step]
    decide: {kind: decision, rows: [standard_n10], order: after}
    headline: global

  - id: circle_only_above
    claim: with the circle alone, passing it above is cheapest
    quotes:
      - {section: V-C, text: "If only the circular obstacle were present, this would be the behavior with the lowest cost."}
      - {section: V-A, text: "However, the circular obstacle is positioned in such a way (y_1^* < 0) that it is more rewarding to pass it above."}
    confirm: the globally optimal loops of the rows pass above when the ellipse is removed
    refute: one of them passes below
    quantities: [side]
    decide: {kind: side, rows: [standard_n10, standard_n16, gran, proposed], side: above}
    readings: circle_only
    headline: global

  - id: long_horizon_detects_first
    claim: gran and the proposed scheme see the ellipse before they decide on a path
    quotes:
      - {section: V-C, text: "Both the MPC with models of different granularity and the proposed MPC scheme detect the ellipsoidal obstacle before deciding on a path."}
    confirm: for gran and proposed, the first plan that reaches the ellipse comes no later than the step from which the plans keep the loop's final side
    refute: one of them settles on its side before any plan reaches the ellipse
    quantities: [detection step, commitment step]
    decide: {kind: decision, rows: [gran, proposed], order: before}
    headline: global

  - id: long_horizon_below
    claim: gran and the proposed scheme pass the circle below, the shorter path
    quotes:
      - {section: V-C, text: "Therefore, both methods select the shorter path below the circular obstacle, resulting in lower overall costs."}
      - {section: Fig. 2, text: "while both other approaches find the shorter path."}
    confirm: both closed loops pass below
    refute: one of them passes above
    quantities: [side, V*]
    decide: {kind: side, rows: [gran, proposed], side: below}
    headline: global

  - id: below_is_cheaper
    claim: the path below costs less in closed loop than the path above
    quotes:
      - {section: V-A, text: "Passing the obstacles above results in a longer path."}
      - {section: V-A, text: "A longer prediction horizon now allows to choose the path with higher short-term cost, as it has lower cost in the long-term."}
    confirm: every loop passing below has a lower V* than every loop passing above (the rows with a 0.2 s plant-step grid)
    refute: some loop passing above is cheaper than one passing below
    quantities: [side, V*]
    decide: {kind: cheaper_path, rows: [standard_n10, standard_n13, standard_n16, nush, gran, proposed]}
    headline: global

  - id: lower_cost_than_standard
    claim: gran and the proposed scheme reach a lower V* than the standard MPC
    quotes:
      - {section: V-C, text: "However, as described before, the shorter horizon results in higher costs, as the longer path is chosen, illustrated by the increased cost compared to the other two methods."}
      - {section: VI, text: "The presented method allows to plan precisely on a short-term horizon while still considering long-term goals by improving the cost-to-go."}
    confirm: V*(gran) and V*(proposed) below V*(standard_n10)
    refute: one of them at or above it
    quantities: [V*]
    decide: {kind: cost_below, rows: [gran, proposed], than: standard_n10}
    headline: global

  - id: costs_equal
    claim: the proposed scheme and gran reach the same V*
    quotes:
      - {section: V-C, text: "While the costs are equal, the proposed method reduces the computational effort by 33% compared to MPC with models of different granularity (226%)."}
    confirm: their V* differ by at most half a unit of the last digit Table I prints (0.1e3)
    refute: they differ by more
    quantities: [V*]
    decide: {kind: cost_equal, rows: [proposed, gran], tolerance: 50.0}
    headline: global

  - id: table1_costs
    claim: Table I's V* of the standard MPC, gran and the proposed scheme
    quotes:
      - {section: V-C, text: "The overall results are shown in Table I."}
    confirm: V* within half a unit of Table I's last printed digit (0.1e3) of the paper's
    refute: farther from it
    quantities: [V*]
    decide: {kind: paper_cost, rows: [standard_n10, gran, proposed], tolerance: 50.0}
    headline: global

  - id: all_reach
    claim: all three controllers reach the target
    quotes:
      - {section: V-C, text: "All three controllers reach the target state eventually, however, cost and computational effort vary."}
    confirm: standard_n10, gran and proposed end within the reach tolerance of the target
    refute: one of them does not
    quantities: [reached]
    decide: {kind: reached, rows: [standard_n10, gran, proposed]}
    headline: global

  - id: fewer_variables
    claim: the proposed scheme covers gran's horizon with fewer decision variables
    quotes:
      - {section: V-B, text: "While the horizon of the proposed method and MPC with models of different granularity covers the same horizon, less decision variables are necessary for the proposed approach."}
      - {section: Abstract, text: "This approach combines the advantage of a long prediction horizon with a reduction of computational effort due to a simplified model and less decision variables."}
    confirm: the proposed OCP has fewer variables than gran's and covers the same time
    refute: as many or more variables, or another horizon time
    quantities: [n_vars, covered time]
    decide: {kind: fewer_vars, rows: [proposed], than: gran, same_horizon: true}
    headline: global

  - id: effort_below_gran
    claim: "the proposed scheme computes less per step than gran (the paper: 33 % less)"
    quotes:
      - {section: V-C, text: "While the costs are equal, the proposed method reduces the computational effort by 33% compared to MPC with models of different granularity (226%)."}
      - {section: VI, text: "The coarse model combined with increased sampling time allows reduced computational effort."}
      - {section: Abstract, text: "A simulation study demonstrates the effectiveness of the proposed method: employing a long prediction horizon with advantages regarding computational complexity."}
    confirm: the effort ratio proposed / gran below 1 (its 95 % interval)
    refute: at or above 1
    quantities: [effort ratio]
    decide: {kind: effort_below, rows: [proposed], than: gran}
    headline: fmincon_like SS

  - id: effort_below_same_span_standard
    claim: over the same time span as a standard MPC, the proposed scheme computes less
    quotes:
      - {section: IV, text: "The time span covered by the prediction horizon is equal for standard MPC and the proposed method. But computational complexity is reduced as the detailed model is only employed for the short-term prediction and less decision variables are used, given the non-uniformly spaced horizon."}
    confirm: the effort ratio proposed / standard_n16 (3.2 s, the detailed model throughout) below 1
    refute: at or above 1
    quantities: [effort ratio, n_vars]
    decide: {kind: effort_below, rows: [proposed], than: standard_n16}
    headline: fmincon_like SS

  - id: standard_least_effort
    claim: the standard MPC (N = 10) computes least
    quotes:
      - {section: V-C, text: "The standard MPC with N = 10 has the lowest computational effort, the average computation time per iteration is 0.27 s (100%)."}
    confirm: every other row's effort over standard_n10's above 1
    refute: some row at or below it
    quantities: [effort ratio]
    decide: {kind: effort_lowest, than: standard_n10}
    headline: fmincon_like SS

  - id: proposed_recursively_feasible
    claim: the proposed scheme is recursively feasible
    quotes:
      - {section: Abstract, text: "The presented Model Predictive Control is recursively feasible."}
      - {section: IV, text: "The predicted states in the long-term horizon do not affect recursive feasibility, as x_{k_s} ∈ X_CI ensures that the optimal control problem remains recursively feasible."}
      - {section: VI, text: "While recursive feasibility is guaranteed, stability is still an issue, which could be addressed using dissipativity theory, similar to showing stability for MPC with a non-uniformly spaced horizon."}
    confirm: after every successful solve the next OCP is feasible (no counterexample; a guarantee is proved by Theorem 1, not by data)
    refute: a next OCP certified infeasible after a successful solve
    quantities: [feasibility]
    decide: {kind: always_feasible, rows: [proposed]}
    headline: global

  - id: gran_recursively_feasible
    claim: recursive feasibility is guaranteed for gran
    quotes:
      - {section: IV, text: "As stability was not yet shown for MPC with models of different granularity, the focus of this work was to first guarantee recursive feasibility, which is guaranteed for MPC with models of different granularity but not for MPC with a non-uniformly spaced horizon."}
    confirm: after every successful solve gran's next OCP is feasible (no counterexample)
    refute: one certified infeasible
    quantities: [feasibility]
    decide: {kind: always_feasible, rows: [gran]}
    headline: global

  - id: ci_at_end_not_guaranteed
    claim: with the CI set at the end of the horizon (NUSH), recursive feasibility is not guaranteed
    quotes:
      - {section: IV, text: "If the control invariant set were at the end of the overall horizon, recursive feasibility could not be guaranteed, as the different sampling times in the short- and long-term horizon do not allow standard MPC theory to guarantee recursive feasibility, i.e., reusing the shifted horizon for the next time step is not possible."}
      - {section: IV, text: "which is guaranteed for MPC with models of different granularity but not for MPC with a non-uniformly spaced horizon."}
    confirm: a next OCP of NUSH certified infeasible after a successful solve (a counterexample)
    refute: nothing a simulation shows (every next OCP feasible leaves the claim undecided)
    quantities: [feasibility]
    decide: {kind: infeasible_once, rows: [nush]}
    headline: global

# Sentences of those sections that no run here decides, and why.
not_decided:
  - {section: IV, text: "Multiple segments extending the original horizon with different simpler models and larger sampling times are also possible. However, the effort of designing and setting up multiple segments could be higher than the resulting benefit.", why: a design effort, not a property of a closed loop}
  - {section: IV, text: "In a first interpretation, the second horizon segment is regarded as an extended horizon compared to the standard MPC horizon. This allows longer predictions, while the computational effort is only slightly increased due to a simplified model and larger sampling times.", why: "'slightly' has no threshold; the effort ratios against standard_n10 are in the effort claims' evidence"}
  - {section: IV, text: "Therefore, the constraints for the long-term horizon do not necessarily have to exactly match the constraints of the short-term horizon.", why: a design freedom; the Z_CI readings use it}
  - {section: IV, text: "Dissipativity theory could be of interest, similar to the stability guarantee in [TanTippettBao2015], when investigating stability for the proposed method.", why: future work}
  - {section: IV, text: "It is also important to note that not any simplified model is suitable to be combined with a detailed model. It must be possible to find a projection function, which is more likely if the coarse model is a reduced model of the detailed model.", why: a remark on model choice; Assumption 3 is checked when a scenario is built}
  - {section: V-C, text: "While the proposed method proved to be beneficial here, this is highly scenario dependent.", why: "a caveat; experiment=montecarlo (reports/montecarlo/) measures how the comparison varies over random scenarios"}
