"""The learned policies in ``control.registry``: registered on import, loaded when made.

    flocking   ``cacer``, ``ddpg`` (the shipped checkpoints), any CACER/DDPG/CACER-DPER ``*.pt``
    pathplan   ``d3qn`` (the shipped checkpoint), any D3QN ``*.pt``

Importing this module imports neither torch nor the networks: ``rl.policies`` loads when one
of them is made. ``hut_mj.policies`` imports it with the other providers.
"""

from __future__ import annotations

from control import registry


def _follower(algo: str):
    def factory(checkpoint=None, **_options):
        """The learned follower of ``checkpoint`` (default: the shipped one); other options
        (those an MPC takes) do not apply to a network and are ignored."""
        from rl.policies import follower  # torch only when a learned follower is asked for

        return follower(checkpoint or algo)
    return factory


def _planner(checkpoint=None):
    from rl.policies import planner

    return planner(checkpoint or "d3qn")


def _follower_file(path: str):
    from rl.policies import follower

    return follower(path)


registry.register("cacer", _follower("cacer"), domain="flocking",
                  summary="the shipped CACER actor (rl/checkpoints/cacer.pt)")
registry.register("ddpg", _follower("ddpg"), domain="flocking",
                  summary="the shipped DDPG actor (rl/checkpoints/ddpg.pt)")
registry.register_loader(".pt", _follower_file, domain="flocking")
registry.register("d3qn", _planner, domain="pathplan",
                  summary="the shipped D3QN planner (rl/checkpoints/d3qn.pt)")
registry.register_loader(".pt", _planner, domain="pathplan")
