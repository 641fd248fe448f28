#!/usr/bin/env bash
# Idempotent set-up: installs the Debian packages in scripts/deps.txt that are
# missing, then builds the catkin workspace (incremental on a second run).
# Usage: scripts/setup.sh [--no-build]
set -eo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# pyenv's python first on PATH breaks catkin (see TOOLCHAIN gotcha 1).
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:${PATH}"

missing=()
for pkg in $(grep -v '^\s*#' "${REPO}/scripts/deps.txt"); do
  dpkg-query -W -f='${Status}' "${pkg}" 2>/dev/null | grep -q "install ok installed" || missing+=("${pkg}")
done
if ((${#missing[@]})); then
  echo "[setup] installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  ${SUDO} apt-get update -qq
  ${SUDO} env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
else
  echo "[setup] all Debian packages present"
fi

[ "${1:-}" = "--no-build" ] && exit 0

cd "${REPO}"
echo "[setup] building the workspace in ${REPO}/build (Release)"
catkin_make --source "${REPO}" --build "${REPO}/build" -j"$(nproc)" \
  -DCMAKE_BUILD_TYPE=Release \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
  -DCATKIN_ENABLE_TESTING=ON
