# Something that happened in a run. Published on /bob/events.

uint8 HIT=1           # a strike goal was hit
uint8 SUCCESS=2       # a reach/navigate goal was reached
uint8 FALL=3          # Bob fell (a non-foot body touched the floor)
uint8 RESET=4         # the simulation was reset
uint8 REJECTED=5      # an input (command, goal, selection, request) was refused; `detail` says why
uint8 TIMEOUT=6       # a goal's time ran out
uint8 SKILL_CHANGED=7 # the running skill changed; `detail` holds its name
uint8 GOAL_SET=8      # a new task goal became active
uint8 FAILED=9        # a goal failed for a reason other than time (e.g. the torso touched a strike target)
uint8 RESPAWN=10      # Bob, fallen, was put back on his feet: on the reference of the skill in `detail`

std_msgs/Header header            # stamp: simulation time
uint8 type
string source                     # node that raised it, e.g. "bob_sim"
string goal_id                    # TaskGoal.id it refers to, if any
string detail                     # human-readable reason or name
geometry_msgs/Point position      # where it happened (hit point, fall point), world frame
float32 value                     # e.g. limb speed toward the target at a hit, m/s
