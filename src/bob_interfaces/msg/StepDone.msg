# A node that takes part in the lock-step loop besides the controller (the script node)
# has handled the BobState of this episode and step, and sent what it had to send for
# it. A simulator in lock-step with the node in its `wait_for_done` parameter takes the
# next step only once the command and this are in, so scripted selections and goals land
# on the same step in every run, however loaded the machine.
uint32 episode
uint64 step
string node                # the sender's node name
