"""`make bench`: speed figures, each bench writing its JSON under results/bench/.

- glance_loop: the glance loop against a bare pybullet replay on one core (glance_loop.json).
- scale: episodes/s on the local and Ray backends with 1 and 2 workers or nodes, against a
  same-run calibration of what 2 processes give on this machine (scale.json).
- capture: not a speed but a reach, each kind's capture region: success from known offsets
  and tilts, the capture radius per object and clearance (capture.json, capture.png).
The others (collaborative, tactile, glances, hold, tilt, rl) say in their own docstrings.
"""
