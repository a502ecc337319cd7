"""The online working phase: matching a scene to a task, reproduction on the perceived objects, placements."""
