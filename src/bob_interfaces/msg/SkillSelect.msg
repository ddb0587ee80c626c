# Which skill Bob should run. Published on /skill_select (transient_local, so a
# late-joining policy node still gets the last selection).
#
# Give exactly one of: a name, an index (>= 0), or a one-hot vector. The policy
# side rejects anything else (unknown name, index out of range, a vector that is
# not one-hot) with a TaskEvent of type REJECTED and keeps the current skill.

std_msgs/Header header     # stamp: when the selection was made; frame_id unused
string name                # skill name as listed by the policy set, e.g. "walk", "spinkick"; "" if unused
int32 index -1             # skill index in the policy set's order; -1 if unused
float32[] one_hot          # one entry per skill, exactly one 1.0 and the rest 0.0; empty if unused
