"""The strike app: `ros2 launch bob_sim app_strike.launch.py rviz:=true mode:=realtime`.

Skills switch on /skill_select, strike goals come on /task_goal; `script:=strike_demo`
sends a scripted run. The app is defined once in bob_sim.apps.definitions; `./bob launch strike`
runs the same definition where `launch` is not installed. `viewer:=true` adds Bob live in the browser
(bob_viewer, its URL printed), `rviz:=true` RViz, `record:=BAG storage:=mcap` an MCAP bag.
"""
from bob_sim.apps.definitions import APPS
from bob_sim.apps.launch_support import launch_description


def generate_launch_description():
    return launch_description(APPS["strike"])
