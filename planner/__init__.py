"""The HATP-style HTN task planner, the interdependence analysis of coactive design, the HUT
domain, social rules, plan rendering and the mixed-initiative arbiter."""
