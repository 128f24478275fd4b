site_name: mgmpc
site_description: >-
  Reproduction and benchmark of "MPC with Models of Different Granularity and a Non-uniformly
  Spaced Prediction Horizon" (ACC 2021)
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The paper:
      - Reproducing Table I: reproducing-table1.md
      - Reading the report: reading-the-report.md
      - Readings and verdicts: readings-and-verdicts.md
      - Ground truth: ground-truth.md
  - Studies:
      - Ablations and sweeps: ablations-and-sweeps.md
      - Horizon search: horizon-search.md
      - On a SLURM cluster: slurm.md
      - Rerun: rerun.md
  - Your own:
      - Your own system: own-system.md
      - Add a model: add-a-model.md
      - Solver backends and benchmarks: solvers.md
      - Add a backend: add-a-backend.md
  - Reference:
      - Bad input, faults and interruptions: faults.md
      - Architecture: architecture.md
      - Development: development.md
      - API reference: api.md
