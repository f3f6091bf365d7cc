#!/usr/bin/env bash
# A throw-away PostgreSQL 15 cluster for the store's tests (sourced, not run):
# `start_test_postgres` installs Debian's PostgreSQL if missing, creates a cluster in a temporary
# directory, starts it on a free loopback port (trust authentication, loopback and a private
# socket directory only) and exports UMBRA_TEST_POSTGRES_URL; `stop_test_postgres` stops it and
# removes the directory. PostgreSQL refuses to run as root, so as root the cluster belongs to
# the `postgres` user the package creates.

# shellcheck source=lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

PG_BIN=/usr/lib/postgresql/15/bin

start_test_postgres() {
  if [[ ! -x "$PG_BIN/initdb" ]]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends postgresql-15 >/dev/null
  fi
  TEST_PG_DIR=$(mktemp -d /tmp/umbra-pg.XXXXXX)
  local run=()
  if [[ "$(id -u)" == 0 ]]; then
    chown postgres "$TEST_PG_DIR"
    run=(runuser -u postgres --)
  fi
  TEST_PG_RUN=("${run[@]}")
  local port
  port=$(free_port)
  "${run[@]}" "$PG_BIN/initdb" -D "$TEST_PG_DIR/data" -U umbra --auth=trust --no-sync -E UTF8 >/dev/null
  "${run[@]}" "$PG_BIN/pg_ctl" -D "$TEST_PG_DIR/data" -l "$TEST_PG_DIR/log" -w start \
    -o "-c listen_addresses=127.0.0.1 -p $port -k $TEST_PG_DIR -c max_connections=300 -c fsync=off" >/dev/null
  export UMBRA_TEST_POSTGRES_URL="postgres://umbra@127.0.0.1:$port/postgres"
}

stop_test_postgres() {
  if [[ -n "${TEST_PG_DIR:-}" && -d "$TEST_PG_DIR" ]]; then
    "${TEST_PG_RUN[@]}" "$PG_BIN/pg_ctl" -D "$TEST_PG_DIR/data" -m immediate -w stop >/dev/null 2>&1 || true
    rm -rf "$TEST_PG_DIR"
  fi
}
