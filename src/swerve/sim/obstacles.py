"""Ground-truth obstacle motion: the one road-user type, :mod:`swerve.obstacles`."""

from swerve.obstacles import YAW_MIN_SPEED, MotionChange, ObstacleTrack, TrackSamples, road_box

__all__ = ["YAW_MIN_SPEED", "MotionChange", "ObstacleTrack", "TrackSamples", "road_box"]
