"""The styles app: `ros2 launch bob_sim app_styles.launch.py policy:=walk_styles rviz:=true`.

One multi-skill policy; /skill_select (name, index or one-hot) picks the skill by the
one-hot it feeds the network; `script:=styles_demo` sends a scripted run. The app is
defined once in bob_sim.apps.definitions; `./bob launch styles` runs the same definition where
`launch` is not installed. `viewer:=true` adds Bob live in the browser (bob_viewer, its
URL printed), `rviz:=true` RViz, `record:=BAG storage:=mcap` an MCAP bag.
"""
from bob_sim.apps.definitions import APPS
from bob_sim.apps.launch_support import launch_description


def generate_launch_description():
    return launch_description(APPS["styles"])
