#!/usr/bin/env bash
# A run of the tool on a real log that several tests read, made once per ctest run (a CTest
# fixture): the ACES raslam+lc map is the published raslam+lc figure, the map mode localize
# tracks on, and the trajectory `raslam eval` is checked on.
#   shared_run.sh RASLAM DEFAULT_DATA_DIR OUT_DIR LOG_UNDER_DATA [raslam run flags...]
# The log is read from $RASLAM_DATA (else DEFAULT_DATA_DIR). Without that folder it exits 77
# (ctest: skipped), or 1 where the data is required (RASLAM_DATA_REQUIRED=1 or CI set).
# RASLAM_TEST_SCAN_LIMIT=N cuts the log to its first N scans (the sanitizer run).
set -euo pipefail
raslam=$1 default_data=$2 out=$3 log=$4
shift 4
data=${RASLAM_DATA:-$default_data}
if [ ! -d "$data" ]; then
  if [ "${RASLAM_DATA_REQUIRED:-}" = 1 ] || [ -n "${CI:-}" ]; then
    echo "shared_run: the real data folder $data is missing and RASLAM_DATA_REQUIRED or CI is set" >&2
    exit 1
  fi
  echo "shared_run: real data folder $data absent (set RASLAM_DATA); skipping"
  exit 77
fi
limit=()
[ -z "${RASLAM_TEST_SCAN_LIMIT:-}" ] || limit=(--max-scans "$RASLAM_TEST_SCAN_LIMIT")
rm -rf "$out"
"$raslam" run "$data/$log" --out "$out" --quiet "${limit[@]}" "$@"
