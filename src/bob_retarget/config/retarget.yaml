# Retargeting options (bob_retarget.pipeline.retarget.load_options). Every key can be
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
# the joint's rotation moves less than half of it (a branch flip, or the outer
# hinges swinging near gimbal lock); such frames are re-solved from their
# neighbour, pulled toward it with this prior weight.
flip_step_rad: 0.5
flip_prior_weight: 0.3
# How Bob's links sit on the source bones, from the motion, never from the zero
# pose (bob_retarget/pipeline/rest.py): the trunk's rest is its most upright frames, knee
# and elbow hinge axes come from the take, feet are flat where they stand flat.
rest:
  upright_tolerance_deg: 5.0  # trunk rest: frames within this of the take's most upright
  hinge_min_range_deg: 1.0    # a knee/elbow is a hinge when the shin sweeps a plane in the thigh's frame at least this far ...
  hinge_min_sweep: 4.0        # ... and this many times its wobble out of that plane (and the plane's normal stands 60+ deg off the bone)
  stance_height_m: 0.03       # a foot stands flat where ankle and toe are this close to their lowest ...
  stance_speed_m_s: 0.3       # ... and this slow (Bob's scale)
  min_frames: 3
# The quality gate (bob_retarget/pipeline/gate.py): a clip past any of these is refused
# (non-zero exit, the failing number, nothing written) unless --write-poor asks
# for it anyway (marked poor). null switches a check off. Every shipped take
# passes with room: docs/retargeting.md.
gate:
  ee_error_mean_cm: 6.0            # shipped takes: 1.2-4.2
  ee_error_max_cm: 20.0            # 3.1-11.6
  orientation_error_mean_deg: 10.0 # 0.7-3.4
  euler_flips_left: 0              # 0
  stance_float_max_cm: 5.0         # 0.04-0.94
  penetration_cm: 1.0              # 0.0
