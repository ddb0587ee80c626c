# PD targets for Bob's actuated joints. Published on /bob/command by a policy or
# controller at the control rate (30 Hz). In lock-step mode the simulation
# advances exactly one control step per command whose `step` equals its own.

std_msgs/Header header
uint64 step                  # the BobState.step this command answers (lock-step); ignored in real-time mode
string[] joint_names         # empty: `positions` is in Bob's canonical joint order
float64[] positions          # PD position targets, rad; finite, one per joint
bool after_reference         # a ReferenceMotion for this step was sent just before (a skill change):
                             # in lock-step the simulator steps on this command only once it has that
                             # reference too (two topics keep no order between them)
