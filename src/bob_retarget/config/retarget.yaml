# Retargeting options (bob_retarget.retarget.RetargetOptions). Every key can be
# overridden per call (`./bob retarget --set ik.iterations=12`, or the Python API).
fps: 30.0                 # clip rate, Hz (Bob's control rate)
loop: auto                # auto | true | false: auto closes clips whose ends meet
clean:
  glitches: true          # repair single-frame glitches (cleaning.py)
  glitch_min_deg: 10.0
ik:
  enabled: true
  iterations: 10          # Gauss-Newton steps over the whole clip
  damping: 0.001
  prior_weight: 0.05      # pull toward the rotation transfer (settles free DoFs)
  floor_weight: 10.0
# Square-root weights of the IK residuals: orientation in rad, positions in m,
# so 1.0 on a body's rotation weighs 1 rad like 1 m on a point.
weights:
  orient:
    pelvis: 1.0
    torso: 1.0
    head: 0.5
    thigh: 1.0
    shin: 0.6
    foot: 0.8
    upper_arm: 0.8
    forearm: 0.6
    hand: 0.2
  position:
    pelvis: 3.0           # root path, scaled by the leg-length ratio
    knee: 0.7
    ankle: 2.0
    elbow: 0.7
    wrist: 1.5
  contact: 30.0           # pinned sole corners in stance
contacts:
  height: 0.05            # m above the floor for a sole edge to count as down (as the clip file counts contact)
  speed: 0.4              # m/s (3-D) at most
  min_frames: 2
  ramp_frames: 2
  still_height: 0.12      # ... or this high while standing still:
  still_speed: 0.15       # m/s
floor:
  percentile: 10          # floor = this percentile of Bob's per-frame lowest point after the transfer
# An Euler flip: a 3-hinge joint's angles move more than this in one frame while
# the joint's rotation moves less than half of it; such frames are re-solved
# from their neighbour.
flip_step_rad: 0.5
