"""The mission line (application layer): the paper's HUT mission planned, flown on the physics
and replanned on what happens.

* ``world`` - the planner's HUT problem built from a mission-suite state (one world, one
  threat model);
* ``steer`` - routing (A*, D3QN, straight), loiter and formation flight as setpoints;
* ``executor`` - one mission's plan run in the simulation: monitoring, replanning, the
  arbiter's modes, the operator's commands, alerts, the log;
* ``display``, ``security`` - what the operator sees; the security-state evaluation;
* ``operators`` - scripted and simulated operators (the paper's participants);
* ``run`` - missions flown on one environment or a batch, their outcomes; the heuristic baseline;
* ``report`` - summary, plan trees, Gantt (planned against executed), map, meshcat recording;
* ``experiment``, ``modes`` - ``hut experiment mission`` and ``hut experiment modes``;
* ``plan_cli`` - ``hut plan`` and ``hut bench planner``.
"""
