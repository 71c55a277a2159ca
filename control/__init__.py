"""Low-level autopilots, the reduced kinematic model and the baseline followers (MPC, greedy,
imitation). Built on the airframes of ``hut_mj``; see the project's issues for the roadmap."""
