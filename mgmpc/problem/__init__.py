"""The problem: models, projections between them, the scenario (obstacles, reference, plant), and
its seeded perturbations. Knows nothing of horizons, solvers or files."""
