"""The navigate app: `ros2 launch bob_sim app_navigate.launch.py policy:=FOLDER rviz:=true mode:=realtime`.

A prior policy (AMP or APP) walks Bob to NAVIGATE goals from /task_goal (frames
`world` and `bob`); the simulator reports SUCCESS, TIMEOUT and FALL per goal and
shows the goal as a marker; `script:=navigate_demo` sends a scripted run. The app
is defined once in bob_sim.apps.definitions; `./bob launch navigate` runs the same definition
where `launch` is not installed. `viewer:=true` adds Bob live in the browser
(bob_viewer, its URL printed), `rviz:=true` RViz, `record:=BAG storage:=mcap` an MCAP bag.
"""
from bob_sim.apps.definitions import APPS
from bob_sim.apps.launch_support import launch_description


def generate_launch_description():
    return launch_description(APPS["navigate"])
