"""Simulation scenes and closed-loop runs built on `MujocoRobot`."""
