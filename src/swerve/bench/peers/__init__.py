"""Peer planners for ``swerve bench planners``: the interface (:mod:`.base`) and the peers.

``nmpc`` (CasADi + IPOPT) and ``reactive`` (commonroad-reactive-planner) need the ``peers``
extra; they are imported on demand so that swerve itself runs without them.
"""

from swerve.bench.peers.base import (
    EgoPose,
    PeerPlan,
    PeerPlanner,
    PlanningContext,
    obstacle_world_box,
)

__all__ = ["EgoPose", "PeerPlan", "PeerPlanner", "PlanningContext", "obstacle_world_box"]
