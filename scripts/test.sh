#!/usr/bin/env bash
# Installs what is missing, builds, runs every gtest and rostest of the suite, and ends with
# "N passed, N failed". Exits non-zero on any failure (catkin_make run_tests alone exits 0).
set -eo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "${REPO}/scripts/setup.sh"
source "${REPO}/scripts/env.sh"

rm -rf "${REPO}/build/test_results"
cd "${REPO}"
# Run the tests even if one fails; the count below decides the exit status.
set +e
catkin_make --source "${REPO}" --build "${REPO}/build" -j"$(nproc)" run_tests 2>&1 | tee "${REPO}/build/run_tests.log"
build_rc=${PIPESTATUS[0]}
set -e
/usr/bin/python3 "${REPO}/scripts/count_tests.py" "${REPO}/build/test_results"
count_rc=$?
if [ "${build_rc}" -ne 0 ]; then
  echo "run_tests failed to build or run (exit ${build_rc}); see build/run_tests.log"
  exit 1
fi
exit ${count_rc}
