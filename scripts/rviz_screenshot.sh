#!/usr/bin/env bash
# Screenshot of rviz showing a trained policy walking (headless, Xvfb):
#   scripts/rviz_screenshot.sh RUN_DIR LEGS METHOD OUT.png [SECONDS]
set -eo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUN="${1:?run directory}"; LEGS="${2:?legs}"; METHOD="${3:?method}"; OUT="${4:?output png}"; WAIT="${5:-12}"
source "${REPO}/scripts/env.sh"
# AGSP_DEVEL: another build's devel folder to use instead of the repo's.
[ -n "${AGSP_DEVEL:-}" ] && source "${AGSP_DEVEL}/setup.bash"
PORT=11711
export ROS_MASTER_URI="http://localhost:${PORT}" DISPLAY=:99
Xvfb :99 -screen 0 1280x1024x24 >/dev/null 2>&1 & XPID=$!
roslaunch -p ${PORT} agsp_sim eval.launch policy:="$(realpath "${RUN}")" legs:="${LEGS}" method:="${METHOD}" rviz:=true \
  > "${REPO}/build/rviz_screenshot.log" 2>&1 & LPID=$!
sleep "${WAIT}"
import -window root "${OUT}"
kill ${LPID}; wait ${LPID} 2>/dev/null || true
kill ${XPID} 2>/dev/null || true
echo "wrote ${OUT}"
