"""Running many closed loops: batch tasks, SLURM, signals and interruption, progress bars."""
