"""The closed loop: solve, apply, repeat; Theorem 1's certificate along it, its figures (V*,
side, clearance), the ground truth of every step, the Rerun recording and the frames a record
holds. Knows nothing of run directories or sweeps."""
