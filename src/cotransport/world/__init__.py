"""The ground truth the planner cannot see: pymunk physics, the simulated ZEN drivers, sensing."""
