"""Low-level autopilots, the reduced kinematic model and the baseline followers (MPC, greedy,
imitation). Built on the airframes of ``hut_mj``; see the project's issues for the roadmap.

The control layer: it reads the suites' observations through ``control.observations`` and
registers its policies in ``control.registry``, and never imports the suites, ``rl`` or the
applications (docs/architecture.md)."""
