# Source this file (". ./env.sh") after scripts/setup_env.sh: it activates the virtual environment
# with the ROS 2 Jazzy wheels, overlays the colcon install/ of this checkout and keeps DDS
# discovery on this machine unless you chose otherwise.
_rms_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ ! -f "$_rms_root/install/setup.bash" ] || [ ! -x "$_rms_root/.venv/bin/python" ]; then
    echo "rail_mem_sim is not set up here yet: run $_rms_root/scripts/setup_env.sh first" >&2
    return 1 2>/dev/null || exit 1
fi
# The colcon and venv scripts read unset variables: relax `set -u` while sourcing them.
case $- in *u*) _rms_nounset=1; set +u ;; *) _rms_nounset= ;; esac
# shellcheck disable=SC1091
. "$_rms_root/.venv/bin/activate"
# ament_index finds the wheels' resources under the venv prefix.
case ":${AMENT_PREFIX_PATH:-}:" in
    *":$VIRTUAL_ENV:"*) ;;
    *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
esac
# shellcheck disable=SC1091
. "$_rms_root/install/setup.bash"
# Without the ros2 CLI, the executables that `ros2 run rail_mem_sim ...` would find go on PATH.
case ":$PATH:" in
    *":$_rms_root/install/rail_mem_sim/lib/rail_mem_sim:"*) ;;
    *) export PATH="$_rms_root/install/rail_mem_sim/lib/rail_mem_sim:$PATH" ;;
esac
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/rail_mem_sim/numba}"  # compiled step kernel, out of the tree
[ -n "$_rms_nounset" ] && set -u
unset _rms_root _rms_nounset
