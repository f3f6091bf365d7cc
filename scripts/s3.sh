#!/usr/bin/env bash
# A throw-away S3-compatible server for the store's scale-out tests (sourced, not run):
# `start_test_s3` installs moto's server from PyPI if missing, starts it on a free loopback port,
# creates the bucket `umbra-test`, and exports UMBRA_TEST_S3_URL with the `AWS_*` variables the
# store's object-store client reads; `stop_test_s3` stops it. moto keeps everything in memory.

# shellcheck source=lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

MOTO_VERSION=5.2.7

start_test_s3() {
  if ! python3 -c "import moto, flask_cors" 2>/dev/null ||
    [[ "$(python3 -c 'import moto; print(moto.__version__)')" != "$MOTO_VERSION" ]]; then
    python3 -m pip install --quiet --disable-pip-version-check "moto[server]==$MOTO_VERSION"
  fi
  local port
  port=$(free_port)
  TEST_S3_LOG=$(mktemp /tmp/umbra-s3.XXXXXX.log)
  python3 -m moto.server -H 127.0.0.1 -p "$port" >"$TEST_S3_LOG" 2>&1 &
  TEST_S3_PID=$!
  if ! python3 - "$port" <<'PY'; then
import sys, time, urllib.request
for _ in range(300):
    try:
        urllib.request.urlopen(urllib.request.Request(f"http://127.0.0.1:{sys.argv[1]}/umbra-test", method="PUT"), timeout=5)
        break
    except OSError:
        time.sleep(0.1)
else:
    sys.exit("the S3 test server did not answer within 30 s")
PY
    cat "$TEST_S3_LOG"
    return 1
  fi
  export UMBRA_TEST_S3_URL="s3://umbra-test"
  export AWS_ENDPOINT="http://127.0.0.1:$port" AWS_ALLOW_HTTP=true AWS_REGION=us-east-1 \
    AWS_ACCESS_KEY_ID=umbra-test AWS_SECRET_ACCESS_KEY=umbra-test
}

stop_test_s3() {
  if [[ -n "${TEST_S3_PID:-}" ]]; then
    kill "$TEST_S3_PID" 2>/dev/null || true
    wait "$TEST_S3_PID" 2>/dev/null || true
    rm -f "$TEST_S3_LOG"
    TEST_S3_PID=
  fi
}
