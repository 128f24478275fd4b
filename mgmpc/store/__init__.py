"""On disk: the record of a run (its files, checksums and verification) and resumable sweeps.
Plain data only: nothing here imports CasADi, the OCP or the loop."""
