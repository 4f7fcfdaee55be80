"""Simulation: scenes, closed-loop runs built on `MujocoRobot`, the failure rule, the UDP emulator."""
