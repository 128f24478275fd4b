"""The MPC: a horizon of segments, the optimal control problem built once from it, and the
initial guesses of its solves. Knows nothing of the closed loop or of files."""
