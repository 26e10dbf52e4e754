"""The live view (Rerun): what the robot, the camera and the segmentation are doing, while they do it.

Opt-in with ``--view`` on the commands that record; ``robot-app view SESSION`` replays a finished
session into the same layout. Logging runs off the control path and drops rather than blocks
(docs/live_view.md).
"""
