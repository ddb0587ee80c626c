# The reference motion Bob follows from a given control step on: which clip, where
# in it, and where its root path lies in the world. Published on /bob/reference by
# the policy node (latched) at the start of every episode and whenever its skill changes. The
# simulation node draws it as the ghost (TF prefix `reference/`,
# /reference/joint_states) and, with root_mode `reference` (or `skill` and hold_root),
# carries Bob's root along it.
#
# The clip's pose at simulation time t (t >= header.stamp):
#   clip time    c = clip_time + (t - header.stamp)      (looping clips go on cycle after cycle)
#   position     p_world = Rz(yaw) p_clip(c) + offset
#   orientation  q_world = Rz(yaw) q_clip(c)

std_msgs/Header header          # stamp: simulation time of `step`; frame_id: "world"
uint32 episode                  # the BobState episode it belongs to; the simulator ignores another episode's
uint64 step                     # the BobState step from which it applies (one the simulator has not reached: stale)
string skill                    # the policy set's skill name, e.g. "walk", "spinkick"
string controller               # what drives the skill: "policy:<name>" or "clip_tracking:<clip>"
bool stand_in                   # true: the skill's own policy is missing and `controller` stands in for it
bool hold_root                  # the controller has no balance of its own (clip tracking): a simulator in
                                # root_mode `skill` carries Bob's root along the reference while it runs
bool respawn                    # put Bob on this reference now, pose and velocities (recovery after a fall:
                                # the simulator does it, reports a RESPAWN event and sends that state again)
string clip                     # the reference clip: a shipped clip's name (e.g. "deepmimic/walk") or a .clip.npz path
float64 clip_time               # s into the clip at header.stamp
float64 yaw                     # rad about Z: the clip's root path is turned by this ...
geometry_msgs/Vector3 offset    # ... then shifted by this (m, world frame)
