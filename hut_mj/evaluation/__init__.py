"""Evaluation harnesses and experiments: the application layer that flies policies on seeded
suite episodes and reports them (see docs/architecture.md).

    hut_mj.evaluation.followers     ``hut compare followers``: flocking followers side by side
    hut_mj.evaluation.pathplan      planners on seeded ``pathplan/navigate`` episodes
    hut_mj.evaluation.experiments   ``hut experiment learning-curves|followers|pathplan``

Policies are looked up by name through ``hut_mj.policies`` (the one registry).
"""
