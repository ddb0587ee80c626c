"""Bob tracks a reference clip: `ros2 launch bob_sim app_playback.launch.py clip:=walk`.

The app is defined once in bob_sim.apps.definitions; `./bob launch playback` runs the same
definition where `launch` is not installed. `viewer:=true` adds Bob live in the browser
(bob_viewer, its URL printed), `rviz:=true` RViz, `record:=BAG storage:=mcap` an MCAP bag.
"""
from bob_sim.apps.definitions import APPS
from bob_sim.apps.launch_support import launch_description


def generate_launch_description():
    return launch_description(APPS["playback"])
