"""Benchmarks: the closed loop's speed (``sim``), the planner's (``plan``), swerve's planner
against its peers (``planners``, ``peers``, ``peer_run``) and the campaign throughput."""
