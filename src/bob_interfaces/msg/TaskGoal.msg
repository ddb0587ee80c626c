# A task goal for Bob. Published on /task_goal (transient_local).
# Positions are in header.frame_id (normally "world": Z up, metres).

uint8 NONE=0        # clear the current goal
uint8 STRIKE=1      # hit a spherical target with a limb
uint8 REACH=2       # bring an end effector to a position
uint8 NAVIGATE=3    # bring the root (pelvis) within `radius` of a position on the ground

std_msgs/Header header           # stamp: when the goal takes effect, simulation time; zero or past: at once
                                 # (a script schedules a target for a given step, whatever the wall clock)
string id                        # caller's name for this goal; echoed in TaskEvents
uint8 type
geometry_msgs/Point position     # target centre (m)
float32 radius                   # target radius (STRIKE/REACH) or success radius (NAVIGATE), m; > 0
string limb                      # STRIKE/REACH: "right_foot", "left_foot", "right_hand", "left_hand"
float32 min_speed                # STRIKE: limb speed toward the target needed for a hit, m/s (0: default 1.5)
float32 timeout                  # s of simulated time before the goal counts as failed; 0: no limit
