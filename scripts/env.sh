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
# DDS on the loopback interface only, over UDP, without shared memory (docs/ros_interface.md,
# "Transport"): rmw_fastrtps leaves the transports to Fast DDS under SYSTEM_DEFAULT, and the
# profile keeps Fast DDS on 127.0.0.1 (LOCALHOST would add a shared-memory transport, and a
# process killed mid-write to it blocks the other writers ~1 s). A range or a profile file of
# your own is kept, with a note that the project's transport is not in use.
_qac_profile="$_qac_root/config/fastdds/loopback_udp.xml"
if [[ -z ${ROS_AUTOMATIC_DISCOVERY_RANGE:-} && -z ${FASTRTPS_DEFAULT_PROFILES_FILE:-} ]]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
  export FASTRTPS_DEFAULT_PROFILES_FILE="$_qac_profile"
elif [[ ${ROS_AUTOMATIC_DISCOVERY_RANGE:-} != SYSTEM_DEFAULT
        || ${FASTRTPS_DEFAULT_PROFILES_FILE:-} != "$_qac_profile" ]]; then
  printf '%s\n' "scripts/env.sh: keeping your ROS_AUTOMATIC_DISCOVERY_RANGE='${ROS_AUTOMATIC_DISCOVERY_RANGE:-}'\
 and FASTRTPS_DEFAULT_PROFILES_FILE='${FASTRTPS_DEFAULT_PROFILES_FILE:-}': the project's loopback\
 UDP transport ($_qac_profile under SYSTEM_DEFAULT) is not in use (docs/ros_interface.md, Transport)" >&2
fi
unset _qac_profile
unset _qac_root
