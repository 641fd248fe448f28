# Source me: the workspace environment with the suite's run-time settings.
#   source scripts/env.sh
_agsp_repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:${PATH}"  # catkin needs Debian's python, not pyenv's
# One thread each: fastest for the suite's small networks on 2 cores (see docs/benchmarks.md).
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
export ROS_HOME="${ROS_HOME:-${_agsp_repo}/build/ros_home}"
if [ -f "${_agsp_repo}/devel/setup.bash" ]; then
  source "${_agsp_repo}/devel/setup.bash"
else
  echo "scripts/env.sh: ${_agsp_repo}/devel/setup.bash missing; run scripts/setup.sh first" >&2
fi
unset _agsp_repo
