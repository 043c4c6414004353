"""Experiments: what swerve runs on the blocks below it (a run, a sweep, a campaign, the
paper's validation, the baselines' tuning, the demo). Nothing below imports from here."""
