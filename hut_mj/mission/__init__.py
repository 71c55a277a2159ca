"""The mission line (application layer): the planner's HUT problem built from the mission
suite's world (``world``), and ``hut plan`` / ``hut bench planner`` on it (``plan_cli``)."""
