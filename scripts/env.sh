# Source this to get the project's environment: the venv and the colcon install (like
# `source /opt/ros/jazzy/setup.bash && source install/setup.bash` on a regular ROS 2 install).
_qac_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$_qac_root/.venv/bin/activate"
if [[ -f "$_qac_root/install/local_setup.bash" ]]; then
  # colcon's setup scripts read unset variables; relax nounset while sourcing them.
  case $- in *u*) _qac_u=1; set +u;; *) _qac_u=0;; esac
  # shellcheck disable=SC1091
  source "$_qac_root/install/local_setup.bash"
  [[ $_qac_u == 1 ]] && set -u
  unset _qac_u
fi
# shellcheck disable=SC1091
source "$_qac_root/scripts/numba_cache_guard.sh"
_qac_numba_cache_guard "$_qac_root"
unset -f _qac_numba_cache_guard
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
unset _qac_root
