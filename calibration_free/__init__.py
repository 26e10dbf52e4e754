"""The method of the paper: view trajectory, optical flow, motion masks, robot and object masks, metrics."""
