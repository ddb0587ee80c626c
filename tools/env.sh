# Source this to work inside Bob's environment: `source tools/env.sh`.
# Activates the project venv (an ament prefix of ROS 2 Kilted wheels) and the
# colcon install space. On a ROS 2 distribution, source /opt/ros/<distro>/setup.bash
# and install/setup.bash instead.
_bob_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_bob_venv="${BOB_VENV:-$_bob_root/.venv}"
if [ ! -x "$_bob_venv/bin/python" ]; then
  echo "Bob's environment is not set up; run 'make setup' (or tools/setup.sh)" >&2
  return 1 2>/dev/null || exit 1
fi
export VIRTUAL_ENV="$_bob_venv"
case ":$PATH:" in *":$_bob_venv/bin:"*) ;; *) export PATH="$_bob_venv/bin:$PATH" ;; esac
export AMENT_PREFIX_PATH="$_bob_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$_bob_venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
_bob_site="$("$_bob_venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
export LD_LIBRARY_PATH="$_bob_venv/lib:$_bob_site/ros_runtime_libs${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# Keep discovery on this machine unless the user asks otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export BOB_ROOT="$_bob_root"
if [ "${1:-}" != "--no-install" ] && [ -f "$_bob_root/install/setup.bash" ]; then
  # shellcheck source=/dev/null
  source "$_bob_root/install/setup.bash"
fi
unset _bob_root _bob_venv _bob_site
