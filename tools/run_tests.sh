#!/usr/bin/env bash
# The test suite: package unit tests (src/*/test) and whole-system tests (tests/).
# Each run gets its own ROS domain and localhost-only discovery, so parallel runs
# (two checkouts, CI beside a developer) never see each other's nodes.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
set +u
# shellcheck source=/dev/null
source tools/env.sh
set -u
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 100 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
echo "[test] ROS_DOMAIN_ID=$ROS_DOMAIN_ID, discovery localhost only"
python -m pytest -p no:cacheprovider "$@"
