# Bob's full simulated state: everything a policy's observation is built from.
# Published by the simulation node on /bob/state after every control step.
# All positions and velocities are in the world frame (Z up, metres, rad, SI).

std_msgs/Header header                         # stamp: simulation time; frame_id: "world"
uint64 step                                    # control steps since the last reset; a JointCommand answers it
uint32 episode                                 # increments on every reset
geometry_msgs/Pose root_pose                   # pelvis pose
geometry_msgs/Twist root_twist                 # pelvis linear (m/s) and angular (rad/s) velocity, world frame
string[] joint_names                           # actuated hinge joints, in Bob's canonical order
float64[] joint_positions                      # rad
float64[] joint_velocities                     # rad/s
string[] body_names                            # Bob's rigid bodies (pelvis first)
# Per-body arrays are flat, in body_names order: a float64[] travels as one block,
# where a Pose[] is a message object per body (at 30 Hz, the Pose[] form cost each
# subscriber 1-2 ms a state to take in Python).
float64[] body_positions                       # 3 per body (x, y, z): body frame origin, m
float64[] body_orientations                    # 4 per body (x, y, z, w, geometry_msgs/Quaternion's order): body frame
float64[] body_linear_velocities               # 3 per body: body origin velocity, m/s
float64[] body_angular_velocities              # 3 per body: rad/s
bool[] body_ground_contact                     # per body: touching the floor now
geometry_msgs/Point com                        # whole-body centre of mass, m
geometry_msgs/Vector3 com_velocity             # m/s
bool fallen                                    # a body other than the feet touches the floor, or the pelvis is too low
string goal_id                                 # the task goal the simulator watches in this step ("": none); a
                                               # policy answers with that goal in view, never a step early or late
