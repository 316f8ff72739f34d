"""Closed-loop position control of the simulated rig: controllers, runner, tracking metrics."""
