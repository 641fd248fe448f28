#!/usr/bin/env bash
# Screenshot of rviz showing a trained policy walking (headless, Xvfb):
#   scripts/rviz_screenshot.sh RUN_DIR LEGS METHOD OUT.png [SECONDS]
# Runs its own ROS master on a free port and Xvfb on a free display, so it can run next to
# another master, X server or screenshot.
set -eo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUN="${1:?run directory}"; LEGS="${2:?legs}"; METHOD="${3:?method}"; OUT="${4:?output png}"; WAIT="${5:-12}"
source "${REPO}/scripts/env.sh"
# AGSP_DEVEL: another build's devel folder to use instead of the repo's.
[ -n "${AGSP_DEVEL:-}" ] && source "${AGSP_DEVEL}/setup.bash"
# A port the kernel reports free (bound and released at once).
PORT="$(python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])')"
# Xvfb picks a free display itself and writes its number to the given file descriptor.
DFILE="$(mktemp)"
XPID=""; LPID=""
cleanup() {
  [ -n "${LPID}" ] && { kill "${LPID}" 2>/dev/null; wait "${LPID}" 2>/dev/null || true; }
  [ -n "${XPID}" ] && kill "${XPID}" 2>/dev/null
  rm -f "${DFILE}"
}
trap cleanup EXIT
Xvfb -displayfd 3 -screen 0 1280x800x24 3>"${DFILE}" >/dev/null 2>&1 & XPID=$!
for _ in $(seq 100); do [ -s "${DFILE}" ] && break; sleep 0.1; done
[ -s "${DFILE}" ] || { echo "Xvfb did not start" >&2; exit 1; }
export ROS_MASTER_URI="http://localhost:${PORT}" DISPLAY=":$(head -n1 "${DFILE}")"
roslaunch -p "${PORT}" agsp_sim eval.launch policy:="$(realpath "${RUN}")" legs:="${LEGS}" method:="${METHOD}" rviz:=true \
  > "${REPO}/build/rviz_screenshot.log" 2>&1 & LPID=$!
sleep "${WAIT}"
import -window root "${OUT}"
echo "wrote ${OUT} (display ${DISPLAY}, ROS port ${PORT})"
