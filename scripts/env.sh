# shellcheck shell=bash
# The one place that makes a shell ready for trigrid: source it (". scripts/env.sh").
# It activates the venv, sources the colcon workspace and keeps DDS on this machine.
_trigrid_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -x "$_trigrid_root/.venv/bin/python" ] || [ ! -f "$_trigrid_root/ros2_ws/install/setup.bash" ]; then
  echo "trigrid: not set up yet; run scripts/setup first" >&2
  return 2 2>/dev/null || exit 2
fi
export TRIGRID_ROOT="$_trigrid_root"
# shellcheck disable=SC1091
. "$TRIGRID_ROOT/.venv/bin/activate"
# The ROS wheels install an ament prefix at the venv root, but nothing announces it.
case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}";; esac
case ":${CMAKE_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}";; esac
# colcon's setup scripts reference unset variables; relax nounset while sourcing.
_trigrid_u="$-"; set +u
# shellcheck disable=SC1091
. "$TRIGRID_ROOT/ros2_ws/install/setup.bash"
case "$_trigrid_u" in *u*) set -u;; esac
unset _trigrid_u _trigrid_root
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT  # the profile below is all of DDS (README)
export FASTRTPS_DEFAULT_PROFILES_FILE="$TRIGRID_ROOT/config/fastdds_loopback.xml"
# A shell's default domain; `trigrid run` and the tests pick a free one of their own per run.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( ($$ % 90) + 10 ))}"
export PYTHONDONTWRITEBYTECODE=1
