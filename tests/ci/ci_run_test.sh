#!/usr/bin/env bash
# .ci/run stops at the first failing step, and sets the data requirement itself.
# Runs the real .ci/run and scripts/ in a scratch copy of the tree, with cmake, ctest, dpkg-query
# and apt-get replaced by stubs that log their calls; then checks that a missing data folder
# fails a real-data test where the data is required and skips it where not.
#   ci_run_test.sh SOURCE_DIR TEST_BINARY_DIR
set -euo pipefail
source_dir=$1
test_binaries=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/raslam-ci-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# The stubs: STUB_CMAKE_STATUS / STUB_CTEST_STATUS are their exit statuses.
mkdir -p "$work/bin"
cat >"$work/bin/cmake" <<'STUB'
#!/usr/bin/env bash
echo "cmake $*" >>"$STUB_LOG"
exit "${STUB_CMAKE_STATUS:-0}"
STUB
cat >"$work/bin/ctest" <<'STUB'
#!/usr/bin/env bash
echo "ctest $* RASLAM_DATA_REQUIRED=${RASLAM_DATA_REQUIRED:-unset} CI=${CI:-unset}" >>"$STUB_LOG"
exit "${STUB_CTEST_STATUS:-0}"
STUB
printf '#!/usr/bin/env bash\nprintf "install ok installed"\n' >"$work/bin/dpkg-query"
printf '#!/usr/bin/env bash\necho "apt-get $*" >>"$STUB_LOG"\nexit 100\n' >"$work/bin/apt-get"
chmod +x "$work/bin/"*

# Runs the scratch copy's .ci/run with the stubs first on PATH and CI unset; prints its status.
run_ci() {
  local tree="$work/tree.$1"
  mkdir -p "$tree/.ci" "$tree/scripts"
  cp "$source_dir/.ci/run" "$tree/.ci/run"
  cp "$source_dir/scripts/test" "$source_dir/scripts/setup" "$source_dir/scripts/sanitize" "$tree/scripts/"
  # The style check reads the git tree, which the scratch copy has not: a stub in its place.
  printf '#!/usr/bin/env bash\necho "check_style" >>"$STUB_LOG"\nexit "${STUB_STYLE_STATUS:-0}"\n' \
    >"$tree/scripts/check_style"
  : >"$work/log.$1"
  local status=0
  env -u CI -u RASLAM_DATA_REQUIRED PATH="$work/bin:$PATH" STUB_LOG="$work/log.$1" \
    STUB_CMAKE_STATUS="$2" STUB_CTEST_STATUS="$3" timeout 60 bash "$tree/.ci/run" \
    >"$work/out.$1" 2>&1 || status=$?
  echo "$status"
}
count() { grep -c "^$1 " "$2" || true; }

# 1. The setup's configure fails: .ci/run fails within the minute and runs nothing after it.
status=$(run_ci setup_fails 1 0)
[ "$status" -ne 0 ] || fail "a failing setup: .ci/run exited 0"
[ "$status" -ne 124 ] || fail "a failing setup: .ci/run still running after 60 s"
[ "$(count cmake "$work/log.setup_fails")" -eq 1 ] || fail "a failing setup: cmake called again: $(cat "$work/log.setup_fails")"
[ "$(count ctest "$work/log.setup_fails")" -eq 0 ] || fail "a failing setup: ctest ran anyway"

# 2. The setup passes and the normal suite fails: no sanitizer run, CI fails.
status=$(run_ci tests_fail 0 8)
[ "$status" -ne 0 ] || fail "a failing suite: .ci/run exited 0"
[ "$(count cmake "$work/log.tests_fail")" -eq 2 ] || fail "a failing suite: cmake calls: $(cat "$work/log.tests_fail")"
[ "$(count ctest "$work/log.tests_fail")" -eq 1 ] || fail "a failing suite: ctest calls: $(cat "$work/log.tests_fail")"
! grep -q "^check_style" "$work/log.tests_fail" || fail "a failing suite: the style check ran anyway"
grep -q "^ctest .* RASLAM_DATA_REQUIRED=1 CI=unset" "$work/log.tests_fail" ||
  fail "the suite ran without RASLAM_DATA_REQUIRED=1: $(cat "$work/log.tests_fail")"

# 3. The suite passes and the style check fails: no sanitizer run, CI fails.
status=$(STUB_STYLE_STATUS=1 run_ci style_fails 0 0)
[ "$status" -ne 0 ] || fail "a failing style check: .ci/run exited 0"
grep -q "^check_style" "$work/log.style_fails" || fail "the style check did not run: $(cat "$work/log.style_fails")"
! grep -q "^cmake .*-DRASLAM_SANITIZE=ON" "$work/log.style_fails" || fail "a failing style check: the sanitizer build ran anyway"

# 4. Everything passes: setup, the suite, then the sanitizer build and suite; CI passes.
status=$(run_ci all_pass 0 0)
[ "$status" -eq 0 ] || fail "all steps pass: .ci/run exited $status: $(cat "$work/out.all_pass")"
[ "$(count ctest "$work/log.all_pass")" -eq 2 ] || fail "all steps pass: ctest calls: $(cat "$work/log.all_pass")"
grep -q "^cmake .*-DRASLAM_SANITIZE=ON" "$work/log.all_pass" || fail "all steps pass: no sanitizer build"
grep -q "^cmake .*-DRASLAM_WARNINGS_AS_ERRORS=ON" "$work/log.all_pass" || fail "all steps pass: CI's build without -Werror"

# 5. A real-data test with the data folder missing: fails where the data is required, skips where not.
aces_test="$test_binaries/io_test"
[ -x "$aces_test" ] || { echo "FAIL: no test binary $aces_test"; exit 1; }
filter=--gtest_filter=CarmenReaderRealDataTest.AcesFramesMatchTheRelations
status=0
env -u CI RASLAM_DATA="$work/no-data" RASLAM_DATA_REQUIRED=1 "$aces_test" "$filter" >"$work/required" 2>&1 || status=$?
[ "$status" -eq 1 ] || fail "data required and missing: exit $status, not 1: $(cat "$work/required")"
grep -q "the real data folder is missing" "$work/required" || fail "data required: not the data failure: $(cat "$work/required")"
status=0
env -u CI -u RASLAM_DATA_REQUIRED RASLAM_DATA="$work/no-data" "$aces_test" "$filter" >"$work/optional" 2>&1 || status=$?
[ "$status" -eq 0 ] || fail "data not required and missing: the test failed: $(cat "$work/optional")"
grep -q "real data folder absent" "$work/optional" || fail "a skip that does not say why: $(cat "$work/optional")"

if [ "$failures" -ne 0 ]; then echo "$failures check(s) failed"; exit 1; fi
echo "ci_run_test: all checks passed"
