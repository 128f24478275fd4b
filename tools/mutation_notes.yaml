# Hand-written parts of reports/mutation.md (rendered by tools/mutation.py).
intro: >-
  A mutation tester changes the code one small piece at a time (a `<` into `<=`, a `+` into a
  `-`, a number, a string, an argument dropped) and runs the tests against each such mutant: a
  test suite that lets a mutant pass would also let that bug pass. `make mutation` runs mutmut
  3.8.1 over the twelve core modules in turn, `make mutation MODULE=certificate` over one. mutmut
  copies the code into `mutants/`, learns from one run of the core's test files which tests call
  which function, and then runs every mutant, forked from that warm process, against the tests
  of the module's own test file (`MODULE_TESTS` in tools/mutation.py) that call the mutated
  function, until the first failure. Outcomes per module: `reports/mutation/*.json`; before the
  tests of issue 17: `reports/mutation/before/`.
removed_intro: >-
  Tests that passed whatever the code did, or whose failure another test implies. The launcher
  tests now compose each launcher config with an override and check the exact plugin class, that
  it is a Hydra `Launcher` and that the override reached its node.
removed_tests:
  - test: tests/test_bad_inputs.py::test_at_least_thirty_bad_inputs
    why: counted the rows of its own parameter table
    now: removed (the 40 run cases and 4 report cases are each a test)
  - test: tests/solvers/test_solvers.py::test_every_backend_is_registered_and_has_a_config
    why: compared the registry with a list restated in the test
    now: "repaired: the backends a user can name (conf/solver/*.yaml) must be exactly those
      registered, each config naming itself, and every backend but ipopt and global is one the
      file's agreement tests run"
  - test: tests/test_sweeps.py::test_launcher_configs_compose[joblib]
    why: only checked that "Launcher" appears in the target string
    now: repaired (exact class, a Hydra Launcher, override `n_jobs=3` reaches it)
  - test: tests/test_sweeps.py::test_launcher_configs_compose[submitit_local]
    why: only checked that "Launcher" appears in the target string
    now: repaired (exact class, a Hydra Launcher, override `timeout_min=3` reaches it)
  - test: tests/test_sweeps.py::test_launcher_configs_compose[submitit_slurm]
    why: only checked that "Launcher" appears in the target string
    now: repaired (as above; the SLURM keys present)
  - test: tests/mpc/test_ocp.py::test_proposed_has_fewer_variables_than_gran
    why: implied by test_number_of_decision_variables (76 < 88 in its table); 6 s of `make test`
    now: removed
score_intro: >-
  score = (killed + timeout) / (mutants - equivalent); "killed %" = killed / mutants, with no
  mutant set aside as equivalent. "no tests": no test of the module's files calls the mutated
  function. "run s": wall time of the module's full `make mutation MODULE=...` run on the shared
  2-core machine (2 mutants at a time, other developers' jobs running: load average 5-9),
  including mutmut's run of the test files to learn which tests call which function; "again s":
  the reruns of the survivors after tests were added (`python tools/mutation.py run --again
  MODULE`). Before: the code and tests of 9df9c0d (main before issue 17's test work) with
  tools/mutation.py, the [tool.mutmut] section and the conftest hook that keeps a mutant to its
  module's test files copied in, each module against the files that held its tests then
  (certificate: test_certificate.py; loop: test_loop.py; metrics: test_loop.py and
  test_certificate.py; records: test_sweeps.py, test_rerun.py and test_loop.py; resume:
  test_sweeps.py; report/tables: test_loop.py; models: test_models.py, whose models.py held the
  linear models only; horizon: test_horizon.py; ocp: test_ocp.py). Its code differs (no
  projection.py, so no before-figure of projection, no parameter layout, no nonlinear models),
  so its mutants are not the same ones, and none is set aside as equivalent there: compare its
  score with the after rows' "killed %". "not run": mutants mutmut never ran because the run
  was stopped; the score counts only the mutants run.

  On 2026-12-23 (issues 22-27) the six modules whose code changed were run again in full, then
  their survivors again after new tests (the "after" rows of certificate, horizon, summary,
  resume, records and ocp; 2 cores, no other jobs): certificate gained the alternative
  candidates and the free boundary input (72 survivors at first, 15 after the tests of the
  loop's alternatives, the free v_ks candidate and its bound label, the tolerance margin and the
  unknown alternative), horizon took validate_controller and variable_count (43 -> 1: each
  refusal's whole line; the one left, variable_count's sign of the first and last models' input
  difference, needs models of different input sizes, which no scenario here has), summary is
  its own module with the exact check's counts (47 -> 5: the decision steps are tested in
  test_decision.py, not through summarize), resume and records have the ledger and the read
  limits (18 -> 6 and 16 -> 10: log wording, mkdir's parents flag, the durable flag that only
  fsyncs). Equivalent mutants of lines the code already had were re-keyed to their new numbers
  with the same argument; the new arguments are below. Looking for survivors found one bug:
  variable_count missed the free v_ks (the size check before building counted 76 variables of a
  78-variable OCP). The other six modules are as of 2026-12-15: every surviving mutant killed or
  argued equivalent. The last four of those (ocp, horizon, projection, models) were finished on
  2026-12-15 in a second pass, by three runs sharing the machine (load 2-9). Why models had
  survived so often: a scenario's models are built once per process and cached, and mutmut
  forks every mutant from a warm process, so tests that go through a scenario never ran the
  constructors' checks; its new tests build every model by hand. Three bugs were found on the
  way and fixed: verify_record's message of a truncated file lost its second half (an f-string
  on a line of its own after the return), Table I in LaTeX printed "nan" for the paper columns
  of a row of one's own, and metrics.penetration gave depth 0 to a sample exactly at an
  obstacle's centre (radius 0 times 1/sqrt(level) with the level floored at 1e-300), where it
  is now the smaller semi-axis.
equivalent_intro: >-
  A mutant is equivalent when no input reachable through the module's callers behaves
  differently. Each line gives the reason; tools/mutation.py checks that the recorded mutated
  line is still the mutant of that name (stale records are listed as survivors).
# mutant name -> the mutated line exactly as mutmut writes it, and why the mutant is equivalent
equivalent:
  mgmpc.mpc.horizon.x_build_horizon__mutmut_10:
    line: 'OmegaConf.structured(ControllerConf), {"name": "XXcustomXX", **dict(controller_cfg)}'
    why: 'a plain mapping''s controller only needs some name to complete the schema (name is MISSING there):
      build_horizon, validate_controller and Horizon read no name'
  mgmpc.mpc.horizon.x_build_horizon__mutmut_11:
    line: 'OmegaConf.structured(ControllerConf), {"name": "CUSTOM", **dict(controller_cfg)}'
    why: 'a plain mapping''s controller only needs some name to complete the schema (name is MISSING there):
      build_horizon, validate_controller and Horizon read no name'
  mgmpc.mpc.horizon.xǁHorizonǁdescribe__mutmut_12:
    line: '"n_long": sum(s.steps for s in rest) if (rest) or True else 0,'
    why: without later segments the sum over them is 0 already
  mgmpc.mpc.horizon.xǁHorizonǁis_boundary__mutmut_3:
    line: return 0 <= k < self.n_nodes - 1 and self.segment_of_node(k) != self.segment_after_node(k)
    why: 'node 0 is never a boundary: every segment has at least one step, so segment_of_node(0) = segment_after_node(0)
      = 0'
  mgmpc.mpc.horizon.xǁHorizonǁsegment_of_node__mutmut_13:
    line: return 0 if k == 0 else int(np.searchsorted(self.start, k, )) - 1
    why: side='left' is np.searchsorted's default
  mgmpc.problem.models.xǁLinearModelǁci_input__mutmut_21:
    line: 'return np.clip(K @ np.asarray(x, None) + c, self.input_lower, self.input_upper)'
    why: 'K is a float matrix: K @ x is float, with the same values, whatever the numeric dtype of x (np.asarray keeps the values either way)'
  mgmpc.problem.models.xǁLinearModelǁci_input__mutmut_23:
    line: 'return np.clip(K @ np.asarray(x, ) + c, self.input_lower, self.input_upper)'
    why: 'K is a float matrix: K @ x is float, with the same values, whatever the numeric dtype of x (np.asarray keeps the values either way)'
  mgmpc.problem.models.xǁLinearModelǁstep__mutmut_11:
    line: return self.A(dt) @ np.asarray(x, float) + self.B(dt) @ np.asarray(u, )
    why: 'K, A(dt) and B(dt) are float matrices: the product is float whatever the dtype of x or u, and
      np.asarray keeps their values'
  mgmpc.problem.models.xǁLinearModelǁstep__mutmut_4:
    line: return self.A(dt) @ np.asarray(x, None) + self.B(dt) @ np.asarray(u, float)
    why: 'K, A(dt) and B(dt) are float matrices: the product is float whatever the dtype of x or u, and
      np.asarray keeps their values'
  mgmpc.problem.models.xǁLinearModelǁstep__mutmut_6:
    line: return self.A(dt) @ np.asarray(x, ) + self.B(dt) @ np.asarray(u, float)
    why: 'K, A(dt) and B(dt) are float matrices: the product is float whatever the dtype of x or u, and
      np.asarray keeps their values'
  mgmpc.problem.models.xǁLinearModelǁstep__mutmut_9:
    line: return self.A(dt) @ np.asarray(x, float) + self.B(dt) @ np.asarray(u, None)
    why: 'K, A(dt) and B(dt) are float matrices: the product is float whatever the dtype of x or u, and
      np.asarray keeps their values'
  mgmpc.problem.models.xǁModelǁat_rest__mutmut_10:
    line: 'return self.state_on_path(x, np.asarray(x, )[list(self.position)], np.zeros(2))'
    why: 'the position entries are only written into state_on_path''s float copy of x (np.array(x, float)): taken from x as ints or as floats they give the same state (the classes inheriting this at_rest use Model.state_on_path; KinematicBicycle overrides both)'
  mgmpc.problem.models.xǁModelǁat_rest__mutmut_8:
    line: 'return self.state_on_path(x, np.asarray(x, None)[list(self.position)], np.zeros(2))'
    why: 'the position entries are only written into state_on_path''s float copy of x (np.array(x, float)): taken from x as ints or as floats they give the same state (the classes inheriting this at_rest use Model.state_on_path; KinematicBicycle overrides both)'
  mgmpc.problem.models.xǁModelǁstep__mutmut_2:
    line: 'return np.asarray(self.discrete()(x, u, dt), None).ravel()'
    why: 'a CasADi DM holds doubles only: np.asarray of the map''s DM output is float64 with or without the dtype'
  mgmpc.problem.models.xǁModelǁstep__mutmut_4:
    line: 'return np.asarray(self.discrete()(x, u, dt), ).ravel()'
    why: 'a CasADi DM holds doubles only: np.asarray of the map''s DM output is float64 with or without the dtype'
  mgmpc.problem.models.xǁNonlinearModelǁ_check_dimensions__mutmut_12:
    line: 'x, u, dt = ca.SX.sym("x", self.nx), ca.SX.sym("XXuXX", self.nu), ca.SX.sym("dt")'
    why: 'these symbols only serve to evaluate discrete_expr once for its shape; the expression is discarded, so their names reach no result, message or function'
  mgmpc.problem.models.xǁNonlinearModelǁ_check_dimensions__mutmut_13:
    line: 'x, u, dt = ca.SX.sym("x", self.nx), ca.SX.sym("U", self.nu), ca.SX.sym("dt")'
    why: 'these symbols only serve to evaluate discrete_expr once for its shape; the expression is discarded, so their names reach no result, message or function'
  mgmpc.problem.models.xǁNonlinearModelǁ_check_dimensions__mutmut_15:
    line: 'x, u, dt = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("XXdtXX")'
    why: 'these symbols only serve to evaluate discrete_expr once for its shape; the expression is discarded, so their names reach no result, message or function'
  mgmpc.problem.models.xǁNonlinearModelǁ_check_dimensions__mutmut_16:
    line: 'x, u, dt = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("DT")'
    why: 'these symbols only serve to evaluate discrete_expr once for its shape; the expression is discarded, so their names reach no result, message or function'
  mgmpc.problem.models.xǁNonlinearModelǁ_check_dimensions__mutmut_6:
    line: 'x, u, dt = ca.SX.sym("XXxXX", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("dt")'
    why: 'these symbols only serve to evaluate discrete_expr once for its shape; the expression is discarded, so their names reach no result, message or function'
  mgmpc.problem.models.xǁNonlinearModelǁ_check_dimensions__mutmut_7:
    line: 'x, u, dt = ca.SX.sym("X", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("dt")'
    why: 'these symbols only serve to evaluate discrete_expr once for its shape; the expression is discarded, so their names reach no result, message or function'
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_74:
    line: "*zip(ocp.x_index, states, strict=None),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_77:
    line: "*zip(ocp.x_index, states, ),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_78:
    line: "*zip(ocp.x_index, states, strict=False),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_81:
    line: "*zip(ocp.u_index, inputs, strict=None),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_84:
    line: "*zip(ocp.u_index, inputs, ),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_85:
    line: "*zip(ocp.u_index, inputs, strict=False),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify__mutmut_22:
    line: "p = np.array([ocp.parameter(xi, ti) for xi, ti in zip(x, times, strict=None)])"
    why: "times is broadcast to the number of rows of x, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify__mutmut_25:
    line: "p = np.array([ocp.parameter(xi, ti) for xi, ti in zip(x, times, )])"
    why: "times is broadcast to the number of rows of x, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify__mutmut_26:
    line: "p = np.array([ocp.parameter(xi, ti) for xi, ti in zip(x, times, strict=False)])"
    why: "times is broadcast to the number of rows of x, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify_closed_loop__mutmut_24:
    line: "for (_, r), c in zip(checked, certs, strict=None):"
    why: "certify returns one certificate per row of previous, which has one row per checked pair, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify_closed_loop__mutmut_27:
    line: "for (_, r), c in zip(checked, certs, ):"
    why: "certify returns one certificate per row of previous, which has one row per checked pair, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify_closed_loop__mutmut_28:
    line: "for (_, r), c in zip(checked, certs, strict=False):"
    why: "certify returns one certificate per row of previous, which has one row per checked pair, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__function__mutmut_6:
    line: "w = ca.SX.sym(\"XXwXX\", ocp.n_w)"
    why: "the name of a CasADi symbol only labels it: the function is called by position"
  mgmpc.closed_loop.certificate.x__function__mutmut_7:
    line: "w = ca.SX.sym(\"W\", ocp.n_w)"
    why: "the name of a CasADi symbol only labels it: the function is called by position"
  mgmpc.closed_loop.certificate.x__function__mutmut_13:
    line: "p = ca.SX.sym(\"XXpXX\", ocp.layout.size)"
    why: "the name of a CasADi symbol only labels it: the function is called by position"
  mgmpc.closed_loop.certificate.x__function__mutmut_14:
    line: "p = ca.SX.sym(\"P\", ocp.layout.size)"
    why: "the name of a CasADi symbol only labels it: the function is called by position"
  mgmpc.closed_loop.certificate.x__function__mutmut_53:
    line: "key = (\"XXcertificateXX\", kind, None if delta is None else round(float(delta), 12))"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.closed_loop.certificate.x__function__mutmut_54:
    line: "key = (\"CERTIFICATE\", kind, None if delta is None else round(float(delta), 12))"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.closed_loop.certificate.x__variable_labels__mutmut_10:
    line: "return ocp.derived_value(None, build)"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.closed_loop.certificate.x__variable_labels__mutmut_14:
    line: "return ocp.derived_value((\"XXvariable_labelsXX\",), build)"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.closed_loop.certificate.x__variable_labels__mutmut_15:
    line: "return ocp.derived_value((\"VARIABLE_LABELS\",), build)"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.closed_loop.certificate.x__function__mutmut_63:
    line: "key = (\"certificate\", kind, None if delta is None else round(float(delta), 13))"
    why: "keys differ only for plant steps equal to 12 digits but not to 13, for which the cached function was built with a step 1e-12 s off; no config gives two such steps"
  mgmpc.closed_loop.certificate.x_candidate__mutmut_1:
    line: "def candidate(ocp: OCP, previous: Plan, x: np.ndarray, delta: float, t: float = 1.0) -> np.ndarray:"
    why: "the candidate is built from the previous solution and the measured state (p[:nx]) only: the time enters the constraints, which candidate does not evaluate"
  mgmpc.closed_loop.certificate.x_candidate__mutmut_18:
    line: "return np.asarray(_function(ocp, \"candidate\", delta)(previous.w, ocp.parameter(x, ))).ravel()"
    why: "the candidate is built from the previous solution and the measured state (p[:nx]) only: the time enters the constraints, which candidate does not evaluate"
  mgmpc.closed_loop.certificate.x_certify__mutmut_10:
    line: "times = np.broadcast_to(np.asarray(t, None), (x.shape[0],))"
    why: "ocp.parameter writes float(t) into a float vector, so the dtype of the time array does not matter"
  mgmpc.closed_loop.certificate.x_certify__mutmut_12:
    line: "times = np.broadcast_to(np.asarray(t, ), (x.shape[0],))"
    why: "ocp.parameter writes float(t) into a float vector, so the dtype of the time array does not matter"
  mgmpc.closed_loop.certificate.x_certify__mutmut_43:
    line: "return _certificates(ocp, _function(ocp, \"XXcertifyXX\", delta), previous, p, tol)"
    why: "any kind other than check and candidate builds the certify function, and the renamed kind is also its cache key"
  mgmpc.closed_loop.certificate.x_certify__mutmut_44:
    line: "return _certificates(ocp, _function(ocp, \"CERTIFY\", delta), previous, p, tol)"
    why: "any kind other than check and candidate builds the certify function, and the renamed kind is also its cache key"
  mgmpc.closed_loop.loop.x_run_closed_loop__mutmut_3:
    line: "fallback: str = \"XXprevious_planXX\","
    why: "the loop only asks whether fallback is 'solver_output'; every other value, the renamed default too, is previous_plan then brake"
  mgmpc.closed_loop.loop.x_run_closed_loop__mutmut_4:
    line: "fallback: str = \"PREVIOUS_PLAN\","
    why: "the loop only asks whether fallback is 'solver_output'; every other value, the renamed default too, is previous_plan then brake"
  mgmpc.closed_loop.loop.x_run_closed_loop__mutmut_6:
    line: "first_guess: str = \"XXholdXX\","
    why: "initial_guesses only asks whether first is 'multistart'; every other value, the renamed default too, is hold"
  mgmpc.closed_loop.loop.x_run_closed_loop__mutmut_7:
    line: "first_guess: str = \"HOLD\","
    why: "initial_guesses only asks whether first is 'multistart'; every other value, the renamed default too, is hold"
  mgmpc.closed_loop.loop.x_run_closed_loop__mutmut_17:
    line: "rng = np.random.default_rng(jitter_seed) if (jitter) or True else None"
    why: "with jitter 0 every guess is multiplied by 1 + 0 * N(0, 1) = 1 exactly, and nothing else draws from the generator"
  mgmpc.closed_loop.loop.x_run_closed_loop__mutmut_28:
    line: "tau = 1.0 if last_ok is None else (t - last_ok.step) * dt"
    why: "tau is read only with a previous solution (the guesses' delta, the previous_plan fallback), and there is none while last_ok is None"
  mgmpc.closed_loop.loop.x__closed_loop__mutmut_10:
    line: "U = np.array([r.u for r in records]).reshape(-2, scenario.plant.nu)"
    why: "numpy's reshape takes any negative size as the one unknown dimension"
  mgmpc.closed_loop.loop.x_run_closed_loop__mutmut_142:
    line: "u=np.asarray(u, None),"
    why: "every branch gives u as a float array already (a slice of w, np.clip of floats, sample_plan, ci_input)"
  mgmpc.closed_loop.loop.x_run_closed_loop__mutmut_144:
    line: "u=np.asarray(u, ),"
    why: "every branch gives u as a float array already (a slice of w, np.clip of floats, sample_plan, ci_input)"
  mgmpc.mpc.guess.x__hold_nodes__mutmut_17:
    line: "if k <= h.n_nodes - 1:"
    why: "OCP.pack writes the inputs of u_index (n_nodes - 1 of them) in order: an input made for the last node is never written"
  mgmpc.mpc.guess.x__hold_nodes__mutmut_18:
    line: "if k < h.n_nodes + 1:"
    why: "OCP.pack writes the inputs of u_index (n_nodes - 1 of them) in order: an input made for the last node is never written"
  mgmpc.mpc.guess.x__shifted_nodes__mutmut_15:
    line: "if k <= h.n_nodes - 1:"
    why: "OCP.pack writes the inputs of u_index (n_nodes - 1 of them) in order: an input made for the last node is never written"
  mgmpc.mpc.guess.x__shifted_nodes__mutmut_16:
    line: "if k < h.n_nodes + 1:"
    why: "OCP.pack writes the inputs of u_index (n_nodes - 1 of them) in order: an input made for the last node is never written"
  mgmpc.mpc.guess.x_homotopy__mutmut_123:
    line: "if k <= h.n_nodes - 1:"
    why: "OCP.pack writes the inputs of u_index (n_nodes - 1 of them) in order: an input made for the last node is never written"
  mgmpc.mpc.guess.x_homotopy__mutmut_124:
    line: "if k < h.n_nodes + 1:"
    why: "OCP.pack writes the inputs of u_index (n_nodes - 1 of them) in order: an input made for the last node is never written"
  mgmpc.mpc.guess.x__shifted_nodes__mutmut_22:
    line: "states[0] = np.zeros_like(states[1])  # replaced by the measured state"
    why: "node 1 belongs to the first segment (every segment has a step, a boundary node belongs to the earlier one), so states[1] has the shape of states[0]"
  mgmpc.mpc.guess.x_hold__mutmut_7:
    line: "x = np.asarray(x, None)"
    why: "the state is a float vector (the measured state, a row of X) and only enters products with float matrices and a float w"
  mgmpc.mpc.guess.x_hold__mutmut_9:
    line: "x = np.asarray(x, )"
    why: "the state is a float vector (the measured state, a row of X) and only enters products with float matrices and a float w"
  mgmpc.mpc.guess.x_homotopy__mutmut_130:
    line: "states[0] = np.asarray(x, None)"
    why: "the state is a float vector (the measured state, a row of X) and only enters products with float matrices and a float w"
  mgmpc.mpc.guess.x_homotopy__mutmut_132:
    line: "states[0] = np.asarray(x, )"
    why: "the state is a float vector (the measured state, a row of X) and only enters products with float matrices and a float w"
  mgmpc.mpc.guess.x_initial_guesses__mutmut_61:
    line: "return [np.array(previous, None)]"
    why: "previous is the float vector w of a solve: np.array copies it with its own dtype"
  mgmpc.mpc.guess.x_initial_guesses__mutmut_63:
    line: "return [np.array(previous, )]"
    why: "previous is the float vector w of a solve: np.array copies it with its own dtype"
  mgmpc.mpc.guess.x_hold__mutmut_18:
    line: "H = ocp.derived_value(None, lambda: frozen(_hold_nodes(ocp, np.eye(first.nx))))"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.mpc.guess.x_hold__mutmut_22:
    line: "H = ocp.derived_value((\"XXholdXX\",), lambda: frozen(_hold_nodes(ocp, np.eye(first.nx))))"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.mpc.guess.x_hold__mutmut_23:
    line: "H = ocp.derived_value((\"HOLD\",), lambda: frozen(_hold_nodes(ocp, np.eye(first.nx))))"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.mpc.guess.x_shifted__mutmut_6:
    line: "(\"XXshiftedXX\", round(float(delta), 12)),"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.mpc.guess.x_shifted__mutmut_7:
    line: "(\"SHIFTED\", round(float(delta), 12)),"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.mpc.guess.x_shifted__mutmut_13:
    line: "(\"shifted\", round(float(delta), 13)),"
    why: "keys differ only for plant steps equal to 12 digits but not to 13, for which the cached operator was built with a step 1e-12 s off; no config gives two such steps"
  mgmpc.mpc.guess.x_initial_guesses__mutmut_2:
    line: "first: str = \"XXholdXX\","
    why: "initial_guesses only asks whether first is 'multistart'; every other value, the renamed default too, is hold"
  mgmpc.mpc.guess.x_initial_guesses__mutmut_3:
    line: "first: str = \"HOLD\","
    why: "initial_guesses only asks whether first is 'multistart'; every other value, the renamed default too, is hold"
  mgmpc.mpc.guess.x_homotopy__mutmut_63:
    line: "half = b * np.sqrt(np.clip(1 - ((pos[inside, 0] - cx_in) / a) ** 2, None, None))"
    why: "a node is inside only if ((p_x - c_x)/a)^2 < 1 - ((p_y - c_y)/b)^2 <= 1, so the clipped value is never negative"
  mgmpc.mpc.guess.x_sample_plan__mutmut_34:
    line: "n = int(np.clip(np.searchsorted(ts, t, side=\"right\") - 1, None, len(us) - 1))"
    why: "sample_plan's callers ask for t >= 0, and segment i is chosen with t >= its first time, so the index is never below 0"
  mgmpc.mpc.guess.x_sample_plan__mutmut_35:
    line: "n = int(np.clip(np.searchsorted(ts, t, side=\"right\") - 1, 0, None))"
    why: "segment i is chosen with t < its last time, so searchsorted(..., 'right') - 1 <= len(ts) - 2 = len(us) - 1 already"
  mgmpc.mpc.guess.x_sample_plan__mutmut_50:
    line: "n = int(np.clip(np.searchsorted(ts, t, side=\"right\") - 1, 0, len(us) + 1))"
    why: "segment i is chosen with t < its last time, so searchsorted(..., 'right') - 1 <= len(ts) - 2 = len(us) - 1 already"
  mgmpc.closed_loop.metrics.x_min_clearance__mutmut_4:
    line: "return float(\"INF\")"
    why: "float(\"INF\") is float(\"inf\")"
  mgmpc.closed_loop.metrics.x_min_clearance__mutmut_11:
    line: "t = 0.0 if times is None else np.asarray(times, None)"
    why: "the sample times are floats (plant_dt * arange), so np.asarray without a dtype gives the same array"
  mgmpc.closed_loop.metrics.x_min_clearance__mutmut_13:
    line: "t = 0.0 if times is None else np.asarray(times, )"
    why: "the sample times are floats (plant_dt * arange), so np.asarray without a dtype gives the same array"
  mgmpc.closed_loop.metrics.x_penetration__mutmut_12:
    line: "s = np.linspace(0.0, 1.0, substeps, endpoint=None)"
    why: "endpoint=None is falsy, as endpoint=False"
  mgmpc.closed_loop.metrics.x_penetration__mutmut_37:
    line: "pts = np.vstack([pts.reshape(-2, 2), positions[-1:]])"
    why: "numpy's reshape takes any negative size as the one unknown dimension"
  mgmpc.closed_loop.metrics.x_penetration__mutmut_53:
    line: "t = times if (o.moving) or True else 0.0"
    why: "a fixed obstacle's centre x + 0 * t does not depend on t"
  mgmpc.closed_loop.metrics.x_penetration__mutmut_54:
    line: "t = times if o.moving else 1.0"
    why: "a fixed obstacle's centre x + 0 * t does not depend on t"
  mgmpc.closed_loop.metrics.x_penetration__mutmut_96:
    line: "out = r * (1.0 / np.sqrt(np.where(centre, 2.0, lv)) - 1.0)"
    why: "the level put in at the centre only keeps 1/sqrt finite there; the outer np.where
      replaces those samples' depth by the smaller semi-axis, so any positive value gives the same"
  mgmpc.closed_loop.metrics.x_stage_costs__mutmut_20:
    line: "u_cost = np.einsum(\"TI,I,TI->T\", du, model.R, du)"
    why: "einsum subscripts only have to be consistent letters: TI,I,TI->T is ti,i,ti->t"
  mgmpc.closed_loop.metrics.x_stage_costs__mutmut_32:
    line: "printed = np.einsum(\"TI,I,TI->T\", e_next, model.Q, e_next) + u_cost"
    why: "einsum subscripts only have to be consistent letters: TI,I,TI->T is ti,i,ti->t"
  mgmpc.closed_loop.metrics.x_stage_costs__mutmut_44:
    line: "alternative = np.einsum(\"TI,I,TI->T\", e_now, model.Q, e_now) + u_cost"
    why: "einsum subscripts only have to be consistent letters: TI,I,TI->T is ti,i,ti->t"
  mgmpc.problem.projection.x__box_samples__mutmut_37:
    line: np.array(np.meshgrid(*[[a, b] for a, b in zip(lo, hi, strict=None)])).reshape(n, -1).T
    why: 'lo and hi have the same length (both nx + nu of the source model: the concatenations in check_assumption3,
      kept by np.where), so strict only changes what a mismatch would do'
  mgmpc.problem.projection.x__box_samples__mutmut_40:
    line: np.array(np.meshgrid(*[[a, b] for a, b in zip(lo, hi, )])).reshape(n, -1).T
    why: 'lo and hi have the same length (both nx + nu of the source model: the concatenations in check_assumption3,
      kept by np.where), so strict only changes what a mismatch would do'
  mgmpc.problem.projection.x__box_samples__mutmut_41:
    line: np.array(np.meshgrid(*[[a, b] for a, b in zip(lo, hi, strict=False)])).reshape(n, -1).T
    why: 'lo and hi have the same length (both nx + nu of the source model: the concatenations in check_assumption3,
      kept by np.where), so strict only changes what a mismatch would do'
  mgmpc.problem.projection.x__box_samples__mutmut_43:
    line: np.array(np.meshgrid(*[[a, b] for a, b in zip(lo, hi, strict=True)])).reshape(n, -2).T
    why: 'NumPy (2.4.6, pinned) infers a reshape dimension given as any negative number, as for -1: the
      same (n, 2^n) corners'
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_24:
    line: "row |= {f\"x_{n}\": v for n, v in zip(plant.state_names, r.x, strict=None)}"
    why: "the plant's state and input names have exactly nx and nu entries (Model checks it), as r.x, r.u and r.x_next do, so strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_27:
    line: "row |= {f\"x_{n}\": v for n, v in zip(plant.state_names, r.x, )}"
    why: "the plant's state and input names have exactly nx and nu entries (Model checks it), as r.x, r.u and r.x_next do, so strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_28:
    line: "row |= {f\"x_{n}\": v for n, v in zip(plant.state_names, r.x, strict=False)}"
    why: "the plant's state and input names have exactly nx and nu entries (Model checks it), as r.x, r.u and r.x_next do, so strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_33:
    line: "row |= {f\"u_{n}\": v for n, v in zip(plant.input_names, r.u, strict=None)}"
    why: "the plant's state and input names have exactly nx and nu entries (Model checks it), as r.x, r.u and r.x_next do, so strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_36:
    line: "row |= {f\"u_{n}\": v for n, v in zip(plant.input_names, r.u, )}"
    why: "the plant's state and input names have exactly nx and nu entries (Model checks it), as r.x, r.u and r.x_next do, so strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_37:
    line: "row |= {f\"u_{n}\": v for n, v in zip(plant.input_names, r.u, strict=False)}"
    why: "the plant's state and input names have exactly nx and nu entries (Model checks it), as r.x, r.u and r.x_next do, so strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_42:
    line: "row |= {f\"x_next_{n}\": v for n, v in zip(plant.state_names, r.x_next, strict=None)}"
    why: "the plant's state and input names have exactly nx and nu entries (Model checks it), as r.x, r.u and r.x_next do, so strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_45:
    line: "row |= {f\"x_next_{n}\": v for n, v in zip(plant.state_names, r.x_next, )}"
    why: "the plant's state and input names have exactly nx and nu entries (Model checks it), as r.x, r.u and r.x_next do, so strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_46:
    line: "row |= {f\"x_next_{n}\": v for n, v in zip(plant.state_names, r.x_next, strict=False)}"
    why: "the plant's state and input names have exactly nx and nu entries (Model checks it), as r.x, r.u and r.x_next do, so strict only changes what a mismatch would do"
  mgmpc.store.records.x_dumps__mutmut_4:
    line: "return json.dumps(data, indent=2, allow_nan=None) + \"\\n\""
    why: "json.dumps only tests allow_nan for truth: None refuses NaN as False does"
  mgmpc.store.records.x__self_checksum__mutmut_8:
    line: "return hashlib.sha256(json.dumps(body, sort_keys=True, allow_nan=None).encode()).hexdigest()"
    why: "json.dumps only tests allow_nan for truth: None refuses NaN as False does"
  mgmpc.store.records.x__cross_check__mutmut_3:
    line: "table = pq.read_table(steps_path, columns=None)"
    why: "reading every column of steps.parquet instead of stage_cost alone gives the same row count and the same stage costs"
  mgmpc.store.records.x__cross_check__mutmut_5:
    line: "table = pq.read_table(steps_path, )"
    why: "reading every column of steps.parquet instead of stage_cost alone gives the same row count and the same stage costs"
  mgmpc.store.records.x_finite__mutmut_19:
    line: "return walk(data, None), bad"
    why: "finite is called with the summary, a dict: its top-level keys start the path with or without a prefix"
  mgmpc.closed_loop.metrics.x__relative__mutmut_2:
    line: "return positions + np.array([obstacle.x, obstacle.y])"
    why: "_relative is called only for a moving obstacle (side_passed handles a fixed one itself), so its fixed branch is never reached"
  mgmpc.closed_loop.metrics.x__relative__mutmut_3:
    line: "return positions - np.array(None)"
    why: "_relative is called only for a moving obstacle (side_passed handles a fixed one itself), so its fixed branch is never reached"
  mgmpc.closed_loop.metrics.x__relative__mutmut_7:
    line: "cx, cy = obstacle.centre(np.asarray(times, None))"
    why: "the sample times are floats (plant_dt * arange), and a moving centre x + vx t is a float array for integer times too"
  mgmpc.closed_loop.metrics.x__relative__mutmut_9:
    line: "cx, cy = obstacle.centre(np.asarray(times, ))"
    why: "the sample times are floats (plant_dt * arange), and a moving centre x + vx t is a float array for integer times too"
  mgmpc.closed_loop.metrics.x_lanes_visited__mutmut_6:
    line: "nearest = np.abs(np.asarray(p_y, None)[:, None] - np.asarray(lanes, float)[None]).argmin(1)"
    why: "the positions are floats (a column of X) and the lane centres numbers: the distances, and their argmin, are the same without the float conversion"
  mgmpc.closed_loop.metrics.x_lanes_visited__mutmut_8:
    line: "nearest = np.abs(np.asarray(p_y, )[:, None] - np.asarray(lanes, float)[None]).argmin(1)"
    why: "the positions are floats (a column of X) and the lane centres numbers: the distances, and their argmin, are the same without the float conversion"
  mgmpc.closed_loop.metrics.x_lanes_visited__mutmut_10:
    line: "nearest = np.abs(np.asarray(p_y, float)[:, None] - np.asarray(lanes, None)[None]).argmin(1)"
    why: "the positions are floats (a column of X) and the lane centres numbers: the distances, and their argmin, are the same without the float conversion"
  mgmpc.closed_loop.metrics.x_lanes_visited__mutmut_12:
    line: "nearest = np.abs(np.asarray(p_y, float)[:, None] - np.asarray(lanes, )[None]).argmin(1)"
    why: "the positions are floats (a column of X) and the lane centres numbers: the distances, and their argmin, are the same without the float conversion"
  mgmpc.store.resume.x__write_index__mutmut_1:
    line: "(sweep_dir / STATE).mkdir(parents=None, exist_ok=True)"
    why: "the sweep directory exists whenever its index is written (the sweep's and the index's lock files are in it), so no parent is ever created"
  mgmpc.store.resume.x__write_index__mutmut_3:
    line: "(sweep_dir / STATE).mkdir(exist_ok=True)"
    why: "the sweep directory exists whenever its index is written (the sweep's and the index's lock files are in it), so no parent is ever created"
  mgmpc.store.resume.x__write_index__mutmut_6:
    line: "(sweep_dir / STATE).mkdir(parents=False, exist_ok=True)"
    why: "the sweep directory exists whenever its index is written (the sweep's and the index's lock files are in it), so no parent is ever created"
  mgmpc.store.resume.x__clear__mutmut_16:
    line: "(run_dir / name).unlink(missing_ok=None)"
    why: "present lists the record files that exist just before; only a concurrent deletion, which the run directory's lock rules out, would make missing_ok matter"
  mgmpc.store.resume.x__clear__mutmut_18:
    line: "(run_dir / name).unlink(missing_ok=False)"
    why: "present lists the record files that exist just before; only a concurrent deletion, which the run directory's lock rules out, would make missing_ok matter"
  mgmpc.store.resume.x__clear__mutmut_14:
    line: "log.warning(\"%s: rerunning (%s); removing %s\", run_dir, why or \"XXno summaryXX\", present)"
    why: "_clear is given no reason only after the record was moved to the pool, when none of the record files is left to name"
  mgmpc.store.resume.x__clear__mutmut_15:
    line: "log.warning(\"%s: rerunning (%s); removing %s\", run_dir, why or \"NO SUMMARY\", present)"
    why: "_clear is given no reason only after the record was moved to the pool, when none of the record files is left to name"
  mgmpc.store.resume.x_code_version__mutmut_25:
    line: "return f\"mgmpc-{metadata.version('MGMPC')}\""
    why: "importlib.metadata normalises distribution names: MGMPC is mgmpc"
  mgmpc.report.sweep.tables.x_table1__mutmut_67:
    line: "t[\"cost_delta_pct\"] = [_pct(a, b) for a, b in zip(t[\"cost\"], t[\"paper_cost\"], strict=None)]"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1__mutmut_70:
    line: "t[\"cost_delta_pct\"] = [_pct(a, b) for a, b in zip(t[\"cost\"], t[\"paper_cost\"], )]"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1__mutmut_75:
    line: "t[\"cost_delta_pct\"] = [_pct(a, b) for a, b in zip(t[\"cost\"], t[\"paper_cost\"], strict=False)]"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1__mutmut_85:
    line: "_pct(a, b) for a, b in zip(t[\"cost_alt\"], t[\"paper_cost\"], strict=None)"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1__mutmut_88:
    line: "_pct(a, b) for a, b in zip(t[\"cost_alt\"], t[\"paper_cost\"], )"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1__mutmut_93:
    line: "_pct(a, b) for a, b in zip(t[\"cost_alt\"], t[\"paper_cost\"], strict=False)"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1__mutmut_103:
    line: "f\"{h}/{c}\" for h, c in zip(t[\"certificate_held\"], t[\"certificate_checked\"], strict=None)"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1__mutmut_106:
    line: "f\"{h}/{c}\" for h, c in zip(t[\"certificate_held\"], t[\"certificate_checked\"], )"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1__mutmut_111:
    line: "f\"{h}/{c}\" for h, c in zip(t[\"certificate_held\"], t[\"certificate_checked\"], strict=False)"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_pattern_matches__mutmut_18:
    line: "rows = {c: s for c, s in zip(grp[\"controller\"], grp[\"side\"], strict=None) if c in paper}"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_pattern_matches__mutmut_21:
    line: "rows = {c: s for c, s in zip(grp[\"controller\"], grp[\"side\"], ) if c in paper}"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_pattern_matches__mutmut_26:
    line: "rows = {c: s for c, s in zip(grp[\"controller\"], grp[\"side\"], strict=False) if c in paper}"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_collect__mutmut_25:
    line: "prov = s.pop(\"provenance\", None) or {}"
    why: "a summary's provenance is a dict or absent: pop's default None or {} both end as {}"
  mgmpc.report.sweep.tables.x_flags__mutmut_26:
    line: "feasible = run.get(\"failures_feasible\", None)"
    why: "pd.notna(None) is False, as int(0) is: no feasibility count adds nothing either way"
  mgmpc.report.sweep.tables.x_flags__mutmut_28:
    line: "feasible = run.get(\"failures_feasible\", )"
    why: "pd.notna(None) is False, as int(0) is: no feasibility count adds nothing either way"
  mgmpc.report.sweep.tables.x__horizon_cells__mutmut_17:
    line: "for n, m in zip(t[\"n_long\"], t[\"long_model\"], strict=None)"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x__horizon_cells__mutmut_20:
    line: "for n, m in zip(t[\"n_long\"], t[\"long_model\"], )"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x__horizon_cells__mutmut_25:
    line: "for n, m in zip(t[\"n_long\"], t[\"long_model\"], strict=False)"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x__horizon_cells__mutmut_32:
    line: "dt2 = [f\"{d:g}\" if n else \"\" for n, d in zip(t[\"n_long\"], t[\"dt2\"], strict=None)]"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x__horizon_cells__mutmut_35:
    line: "dt2 = [f\"{d:g}\" if n else \"\" for n, d in zip(t[\"n_long\"], t[\"dt2\"], )]"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x__horizon_cells__mutmut_40:
    line: "dt2 = [f\"{d:g}\" if n else \"\" for n, d in zip(t[\"n_long\"], t[\"dt2\"], strict=False)]"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_effort_cells__mutmut_5:
    line: "for m, lo, hi in zip(*(t[c] for c in BENCH_COLUMNS), strict=None)"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_effort_cells__mutmut_7:
    line: "for m, lo, hi in zip(*(t[c] for c in BENCH_COLUMNS), )"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_effort_cells__mutmut_8:
    line: "for m, lo, hi in zip(*(t[c] for c in BENCH_COLUMNS), strict=False)"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1_latex__mutmut_87:
    line: "strict=None,"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1_latex__mutmut_99:
    line: "removed: strict=True,"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_table1_latex__mutmut_116:
    line: "strict=False,"
    why: "the zipped columns are columns of one frame, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.report.sweep.tables.x_commit_note__mutmut_8:
    line: "short = [s.removeprefix(\"-dirty\")[:12] + s[len(s.removesuffix(\"-dirty\")) :] for s in shas]"
    why: "a commit is 40 hex digits: its first 12 are the same whether the -dirty suffix is cut off before or not at all"
  mgmpc.report.sweep.tables.x_commit_note__mutmut_9:
    line: "short = [s.removesuffix(\"XX-dirtyXX\")[:12] + s[len(s.removesuffix(\"-dirty\")) :] for s in shas]"
    why: "a commit is 40 hex digits: its first 12 are the same whether the -dirty suffix is cut off before or not at all"
  mgmpc.report.sweep.tables.x_commit_note__mutmut_10:
    line: "short = [s.removesuffix(\"-DIRTY\")[:12] + s[len(s.removesuffix(\"-dirty\")) :] for s in shas]"
    why: "a commit is 40 hex digits: its first 12 are the same whether the -dirty suffix is cut off before or not at all"
  mgmpc.report.sweep.tables.x_table1__mutmut_132:
    line: "t[\"global_cost\"] = [best[\"cost\"].get(c, None) for c in t[\"controller\"]]"
    why: "pandas stores None among floats as NaN, and a global_cost column that is all None is shown and written as missing as one of NaN is"
  mgmpc.report.sweep.tables.x_table1__mutmut_134:
    line: "t[\"global_cost\"] = [best[\"cost\"].get(c, ) for c in t[\"controller\"]]"
    why: "pandas stores None among floats as NaN, and a global_cost column that is all None is shown and written as missing as one of NaN is"
  mgmpc.report.sweep.tables.x_to_markdown__mutmut_3:
    line: "return shown.astype(object).where(shown.notna(), \"–\").to_markdown(index=None)"
    why: "pandas passes index=None to tabulate as showindex=None, which shows no index, as False does"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_37:
    line: "p = ca.SX.sym(\"XXpXX\", layout.size)"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_38:
    line: "p = ca.SX.sym(\"P\", layout.size)"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_70:
    line: "lbx.append(np.asarray(lo, None))"
    why: "the values are float arrays already (bounds from the models, states and solution vectors), so the conversion without a dtype keeps them float"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_72:
    line: "lbx.append(np.asarray(lo, ))"
    why: "the values are float arrays already (bounds from the models, states and solution vectors), so the conversion without a dtype keeps them float"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_75:
    line: "ubx.append(np.asarray(hi, None))"
    why: "the values are float arrays already (bounds from the models, states and solution vectors), so the conversion without a dtype keeps them float"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_77:
    line: "ubx.append(np.asarray(hi, ))"
    why: "the values are float arrays already (bounds from the models, states and solution vectors), so the conversion without a dtype keeps them float"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_89:
    line: "lo, hi = np.broadcast_to(lo, size).astype(None), np.broadcast_to(hi, size).astype(float)"
    why: "the values are float arrays already (bounds from the models, states and solution vectors), so the conversion without a dtype keeps them float"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_94:
    line: "lo, hi = np.broadcast_to(lo, size).astype(float), np.broadcast_to(hi, size).astype(None)"
    why: "the values are float arrays already (bounds from the models, states and solution vectors), so the conversion without a dtype keeps them float"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_113:
    line: "equality.extend(bool(a == b) for a, b in zip(lo, hi, strict=None))"
    why: "the zipped sequences have one length by construction (bounds of one block; lbg and ubg of one NLP), so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_116:
    line: "equality.extend(bool(a == b) for a, b in zip(lo, hi, ))"
    why: "the zipped sequences have one length by construction (bounds of one block; lbg and ubg of one NLP), so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_117:
    line: "equality.extend(bool(a == b) for a, b in zip(lo, hi, strict=False))"
    why: "the zipped sequences have one length by construction (bounds of one block; lbg and ubg of one NLP), so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_210:
    line: "for i, (ob, sym) in enumerate(zip(scenario.obstacles, obstacles, strict=None)):"
    why: "obstacles has one entry (None or the parameters) per scenario obstacle by construction, so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_213:
    line: "for i, (ob, sym) in enumerate(zip(scenario.obstacles, obstacles, )):"
    why: "obstacles has one entry (None or the parameters) per scenario obstacle by construction, so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_214:
    line: "for i, (ob, sym) in enumerate(zip(scenario.obstacles, obstacles, strict=False)):"
    why: "obstacles has one entry (None or the parameters) per scenario obstacle by construction, so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_233:
    line: "level = ob.level(px, py, t_k) if (ob.moving) or True else ob.level(px, py)"
    why: "a static obstacle has vx = vy = 0 and CasADi simplifies x + 0 * t to x, so ob.level(px, py, t_k) is the expression ob.level(px, py) (ca.is_equal)"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_360:
    line: "seg_cost[j_out] = quadratic_cost(z, v, seg_out.Q, seg_out.R, *refs[j_out])"
    why: "seg_cost[j_out] is still 0 at its segment's boundary node (its stages and terminal cost come after), so = and += give the same expression"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_521:
    line: "cost_terms=ca.Function(\"XXcost_termsXX\", [w_all, p], [ca.vertcat(*seg_cost)]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_522:
    line: "cost_terms=ca.Function(\"COST_TERMS\", [w_all, p], [ca.vertcat(*seg_cost)]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_529:
    line: "constraints=ca.Function(\"XXconstraintsXX\", [w_all, p], [g_all]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_530:
    line: "constraints=ca.Function(\"CONSTRAINTS\", [w_all, p], [g_all]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_single_shooting__mutmut_91:
    line: "equality=[bool(a == b) for a, b in zip(lbg_ss, ubg_ss, strict=None)],"
    why: "the zipped sequences have one length by construction (bounds of one block; lbg and ubg of one NLP), so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_single_shooting__mutmut_94:
    line: "equality=[bool(a == b) for a, b in zip(lbg_ss, ubg_ss, )],"
    why: "the zipped sequences have one length by construction (bounds of one block; lbg and ubg of one NLP), so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_single_shooting__mutmut_95:
    line: "equality=[bool(a == b) for a, b in zip(lbg_ss, ubg_ss, strict=False)],"
    why: "the zipped sequences have one length by construction (bounds of one block; lbg and ubg of one NLP), so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_single_shooting__mutmut_102:
    line: "lift=ca.Function(\"XXliftXX\", [u_all, p], [ca.substitute(nlp[\"x\"], x_sym, x_sim)]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_single_shooting__mutmut_103:
    line: "lift=ca.Function(\"LIFT\", [u_all, p], [ca.substitute(nlp[\"x\"], x_sym, x_sim)]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.xǁOCPǁpack__mutmut_4:
    line: "w = np.zeros((self.n_w, *np.shape(states[1])[1:]))"
    why: "every node's state has the same trailing column axis, so states[1] gives the shape states[0] does"
  mgmpc.mpc.ocp.xǁOCPǁparameter__mutmut_4:
    line: "return np.concatenate([np.asarray(x, None), [float(t)], self.scenario_values])"
    why: "the values are float arrays already (bounds from the models, states and solution vectors), so the conversion without a dtype keeps them float"
  mgmpc.mpc.ocp.xǁOCPǁparameter__mutmut_6:
    line: "return np.concatenate([np.asarray(x, ), [float(t)], self.scenario_values])"
    why: "the values are float arrays already (bounds from the models, states and solution vectors), so the conversion without a dtype keeps them float"
  mgmpc.mpc.ocp.xǁOCPǁsegment_costs__mutmut_1:
    line: "def segment_costs(self, w: np.ndarray, x_current: np.ndarray, t: float = 1.0) -> np.ndarray:"
    why: "the objective does not depend on the time (only the obstacles' places do, in the constraints)"
  mgmpc.mpc.ocp.xǁOCPǁsegment_costs__mutmut_10:
    line: "return np.asarray(self.cost_terms(w, self.parameter(x_current, ))).ravel()"
    why: "the objective does not depend on the time (only the obstacles' places do, in the constraints)"
  mgmpc.mpc.ocp.xǁOCPǁsolve__mutmut_73:
    line: "success=bool(stats.get(\"success\", None)),"
    why: "bool(None) is False, the default the line gives"
  mgmpc.mpc.ocp.xǁOCPǁsolve__mutmut_75:
    line: "success=bool(stats.get(\"success\", )),"
    why: "bool(None) is False, the default the line gives"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_109:
    line: "*zip(ocp.x_index, states, strict=None),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_112:
    line: "*zip(ocp.x_index, states, ),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_113:
    line: "*zip(ocp.x_index, states, strict=False),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_116:
    line: "*zip(ocp.u_index, inputs, strict=None),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_119:
    line: "*zip(ocp.u_index, inputs, ),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_120:
    line: "*zip(ocp.u_index, inputs, strict=False),"
    why: "the loop appends exactly one state and one input per node k < n_nodes - 1, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x__variable_labels__mutmut_22:
    line: "return ocp.derived_value(None, build)"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.closed_loop.certificate.x__variable_labels__mutmut_26:
    line: "return ocp.derived_value((\"XXvariable_labelsXX\",), build)"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.closed_loop.certificate.x__variable_labels__mutmut_27:
    line: "return ocp.derived_value((\"VARIABLE_LABELS\",), build)"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_229:
    line: "for i, (ob, sym) in enumerate(zip(scenario.obstacles, obstacles, strict=None)):"
    why: "obstacles has one entry (None or the parameters) per scenario obstacle by construction, so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_232:
    line: "for i, (ob, sym) in enumerate(zip(scenario.obstacles, obstacles, )):"
    why: "obstacles has one entry (None or the parameters) per scenario obstacle by construction, so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_233:
    line: "for i, (ob, sym) in enumerate(zip(scenario.obstacles, obstacles, strict=False)):"
    why: "obstacles has one entry (None or the parameters) per scenario obstacle by construction, so strict only changes what a mismatch would do"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_252:
    line: "level = ob.level(px, py, t_k) if (ob.moving) or True else ob.level(px, py)"
    why: "a static obstacle has vx = vy = 0 and CasADi simplifies x + 0 * t to x, so ob.level(px, py, t_k) is the expression ob.level(px, py) (ca.is_equal)"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_387:
    line: "seg_cost[j_out] = quadratic_cost(z, v, seg_out.Q, seg_out.R, *refs[j_out])"
    why: "seg_cost[j_out] is still 0 at its segment's boundary node (its stages and terminal cost come after), so = and += give the same expression"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_548:
    line: "cost_terms=ca.Function(\"XXcost_termsXX\", [w_all, p], [ca.vertcat(*seg_cost)]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_549:
    line: "cost_terms=ca.Function(\"COST_TERMS\", [w_all, p], [ca.vertcat(*seg_cost)]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_556:
    line: "constraints=ca.Function(\"XXconstraintsXX\", [w_all, p], [g_all]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.mpc.ocp.x_build_ocp__mutmut_557:
    line: "constraints=ca.Function(\"CONSTRAINTS\", [w_all, p], [g_all]),"
    why: "the name of a CasADi symbol or function only labels it: it is called by position"
  mgmpc.store.records.x_self_checksum__mutmut_8:
    line: "return hashlib.sha256(json.dumps(body, sort_keys=True, allow_nan=None).encode()).hexdigest()"
    why: "json.dumps only tests allow_nan for truth: None refuses NaN as False does"
  mgmpc.closed_loop.certificate.x__function__mutmut_55:
    line: "key = (\"XXcertificateXX\", kind, None if delta is None else round(float(delta), 12), how)"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.closed_loop.certificate.x__function__mutmut_56:
    line: "key = (\"CERTIFICATE\", kind, None if delta is None else round(float(delta), 12), how)"
    why: "a cache key of OCP.derived_value only has to differ from the other keys (hold, shifted, variable_labels, certificate), which the renamed or None key still does"
  mgmpc.closed_loop.certificate.x__function__mutmut_65:
    line: "key = (\"certificate\", kind, None if delta is None else round(float(delta), 13), how)"
    why: "delta is the plant step of a run (0.2 s, or a value given with a few decimals): rounded to 12 or to 13 decimals it gives the same key, and one run passes one delta"
  mgmpc.closed_loop.certificate.x_certify__mutmut_36:
    line: "f = _function(ocp, \"XXcertifyXX\", delta, _construction(alternative))"
    why: "the kind only keys the cache of built functions: 'check' and the renamed kind still key different functions"
  mgmpc.closed_loop.certificate.x_certify__mutmut_37:
    line: "f = _function(ocp, \"CERTIFY\", delta, _construction(alternative))"
    why: "the kind only keys the cache of built functions: 'check' and the renamed kind still key different functions"
  mgmpc.closed_loop.certificate.x__candidate_expr__mutmut_41:
    line: "n = int(np.searchsorted(first_times, t_old + TIME_TOL, )) - 1"
    why: "t_old + TIME_TOL equals no node time (node times are sums of steps of at least 1e-6 s; TIME_TOL is 1e-9 s beyond t_old), so searchsorted's left and right sides give the same index"
  mgmpc.closed_loop.certificate.x_certify_closed_loop__mutmut_47:
    line: "for i, ((_, r), c) in enumerate(zip(checked, certs, strict=None)):"
    why: "the lists zipped are built one entry per checked step (certs, the rows of previous) or per alternative name (others), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify_closed_loop__mutmut_50:
    line: "for i, ((_, r), c) in enumerate(zip(checked, certs, )):"
    why: "the lists zipped are built one entry per checked step (certs, the rows of previous) or per alternative name (others), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify_closed_loop__mutmut_51:
    line: "for i, ((_, r), c) in enumerate(zip(checked, certs, strict=False)):"
    why: "the lists zipped are built one entry per checked step (certs, the rows of previous) or per alternative name (others), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify_closed_loop__mutmut_56:
    line: "r.alternatives = {name: alt[i] for name, alt in zip(names, others, strict=None)}"
    why: "the lists zipped are built one entry per checked step (certs, the rows of previous) or per alternative name (others), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify_closed_loop__mutmut_59:
    line: "r.alternatives = {name: alt[i] for name, alt in zip(names, others, )}"
    why: "the lists zipped are built one entry per checked step (certs, the rows of previous) or per alternative name (others), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.certificate.x_certify_closed_loop__mutmut_60:
    line: "r.alternatives = {name: alt[i] for name, alt in zip(names, others, strict=False)}"
    why: "the lists zipped are built one entry per checked step (certs, the rows of previous) or per alternative name (others), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.mpc.horizon.x_build_horizon__mutmut_97:
    line: "controller_cfg.get(\"boundary_input\", None) == \"free\","
    why: "a controller mapping without boundary_input reads as projected: any default other than 'free' compares unequal to 'free', as 'projected' does"
  mgmpc.mpc.horizon.x_build_horizon__mutmut_99:
    line: "controller_cfg.get(\"boundary_input\", ) == \"free\","
    why: "a controller mapping without boundary_input reads as projected: any default other than 'free' compares unequal to 'free', as 'projected' does"
  mgmpc.mpc.horizon.x_build_horizon__mutmut_102:
    line: "controller_cfg.get(\"boundary_input\", \"XXprojectedXX\") == \"free\","
    why: "a controller mapping without boundary_input reads as projected: any default other than 'free' compares unequal to 'free', as 'projected' does"
  mgmpc.mpc.horizon.x_build_horizon__mutmut_103:
    line: "controller_cfg.get(\"boundary_input\", \"PROJECTED\") == \"free\","
    why: "a controller mapping without boundary_input reads as projected: any default other than 'free' compares unequal to 'free', as 'projected' does"
  mgmpc.mpc.horizon.x_variable_count__mutmut_9:
    line: "inputs = sum(n * m.nu for n, m in zip(steps, models, strict=None))"
    why: "steps and models are built from the same list of segments, one entry each, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.mpc.horizon.x_variable_count__mutmut_12:
    line: "inputs = sum(n * m.nu for n, m in zip(steps, models, ))"
    why: "steps and models are built from the same list of segments, one entry each, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.mpc.horizon.x_variable_count__mutmut_13:
    line: "inputs = sum(n * m.nu for n, m in zip(steps, models, strict=False))"
    why: "steps and models are built from the same list of segments, one entry each, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.mpc.horizon.x_variable_count__mutmut_37:
    line: "return models[0].nx + sum(n * m.nx for n, m in zip(steps, models, strict=None)) + inputs"
    why: "steps and models are built from the same list of segments, one entry each, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.mpc.horizon.x_variable_count__mutmut_40:
    line: "return models[0].nx + sum(n * m.nx for n, m in zip(steps, models, )) + inputs"
    why: "steps and models are built from the same list of segments, one entry each, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.mpc.horizon.x_variable_count__mutmut_41:
    line: "return models[0].nx + sum(n * m.nx for n, m in zip(steps, models, strict=False)) + inputs"
    why: "steps and models are built from the same list of segments, one entry each, so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_24:
    line: "row |= {f\"x_{n}\": v for n, v in zip(plant.state_names, r.x, strict=None)}"
    why: "a StepRecord's x, x_next and u have the plant model's nx and nu entries (the loop steps the plant's own model), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_27:
    line: "row |= {f\"x_{n}\": v for n, v in zip(plant.state_names, r.x, )}"
    why: "a StepRecord's x, x_next and u have the plant model's nx and nu entries (the loop steps the plant's own model), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_28:
    line: "row |= {f\"x_{n}\": v for n, v in zip(plant.state_names, r.x, strict=False)}"
    why: "a StepRecord's x, x_next and u have the plant model's nx and nu entries (the loop steps the plant's own model), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_33:
    line: "row |= {f\"u_{n}\": v for n, v in zip(plant.input_names, r.u, strict=None)}"
    why: "a StepRecord's x, x_next and u have the plant model's nx and nu entries (the loop steps the plant's own model), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_36:
    line: "row |= {f\"u_{n}\": v for n, v in zip(plant.input_names, r.u, )}"
    why: "a StepRecord's x, x_next and u have the plant model's nx and nu entries (the loop steps the plant's own model), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_37:
    line: "row |= {f\"u_{n}\": v for n, v in zip(plant.input_names, r.u, strict=False)}"
    why: "a StepRecord's x, x_next and u have the plant model's nx and nu entries (the loop steps the plant's own model), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_42:
    line: "row |= {f\"x_next_{n}\": v for n, v in zip(plant.state_names, r.x_next, strict=None)}"
    why: "a StepRecord's x, x_next and u have the plant model's nx and nu entries (the loop steps the plant's own model), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_45:
    line: "row |= {f\"x_next_{n}\": v for n, v in zip(plant.state_names, r.x_next, )}"
    why: "a StepRecord's x, x_next and u have the plant model's nx and nu entries (the loop steps the plant's own model), so the lengths match and strict only changes what a mismatch would do"
  mgmpc.closed_loop.summary.x_steps_frame__mutmut_46:
    line: "row |= {f\"x_next_{n}\": v for n, v in zip(plant.state_names, r.x_next, strict=False)}"
    why: "a StepRecord's x, x_next and u have the plant model's nx and nu entries (the loop steps the plant's own model), so the lengths match and strict only changes what a mismatch would do"

not_mutated: >-
  mutmut 3 mutates function bodies only: module-level constants and functions with decorators
  other than `@staticmethod`/`@classmethod` are left alone. In the core these are the cached
  layouts of `Horizon` (`start`, `n_nodes`, `times`, `_lifts`), `OCP._segment_layout`,
  `OCP._bounds`, `SolveResult.max_violation`, `StepRecord.plan`/`cost_terms`, the properties
  `LinearModel.nx`/`nu`, `OCP.n_vars`/`n_constraints`, and the constants `DEFAULT_TOL`
  (certificate), `INFLATE` (guess), `INSIDE_TOL`, `TABLE1_COLUMNS`, `DIGITS` (report/tables).
  Tests pin them directly: `test_node_membership_of_the_proposed_grid` (start, times, n_nodes,
  read-only), `test_unpack_projects_the_boundary_node_into_the_coarse_space` (segment layout),
  `test_solve_reports_what_the_solver_returned` (bounds, max_violation),
  `test_velocity_index_and_brake_law` (nx, nu), `test_number_of_decision_variables` (n_vars),
  `test_certificate_tolerance_is_pinned`, `test_homotopy_guess_by_hand`, `test_flags`,
  `test_table1_columns_by_hand`, `test_display_rounding_and_missing_values`.
