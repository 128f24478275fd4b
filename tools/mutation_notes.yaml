# Hand-written parts of reports/mutation.md (rendered by tools/mutation.py).
intro: >-
  `make mutation` runs mutmut over the core modules; `make mutation MODULE=certificate` one of them.
  For every mutant mutmut runs only the tests that call the mutated function (learned from one run
  of the test selection in `[tool.mutmut]` of pyproject.toml), forked from a warm process, until
  the first failure. Outcomes per module are in `reports/mutation/*.json` (before the tests were
  improved: `reports/mutation/before/`).
removed_intro: ""
removed_tests: []
score_intro: ""
equivalent_intro: ""
# mutant name -> the mutated line exactly as mutmut writes it, and why the mutant is equivalent
equivalent: {}
not_mutated: ""
