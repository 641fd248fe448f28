#!/usr/bin/env bash
# roslaunch <machine env-loader="..."> for remote sims: the suite's environment, then the command.
source "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/env.sh" >/dev/null
exec "$@"
