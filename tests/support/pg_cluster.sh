#!/usr/bin/env bash
# A throwaway PostgreSQL 15 cluster for the test suite (issue #20).
#   tests/support/pg_cluster.sh start DIR   initdb in DIR/data and start it; prints its URI
#   tests/support/pg_cluster.sh stop DIR    stop it (nothing left running) and remove DIR/data
#   tests/support/pg_cluster.sh uri DIR     the URI the tests get as VERBD_TEST_POSTGRES
#   tests/support/pg_cluster.sh bindir      where the server binaries are (exit 1: not found)
#
# The cluster trusts the user `verbd` (a superuser, so it may CREATE
# DATABASE), runs with fsync off (a crash of a test cluster loses nothing
# anyone needs) and listens only on a Unix socket in DIR: no TCP port to
# collide with another cluster or another build. The server refuses to run
# as root, so as root (CI) initdb and the server run as the `postgres` system
# user and DIR is chowned to it; as any other user they run as that user.
# A cluster left running by an earlier, killed run in DIR is stopped and
# replaced, not an error. The server binaries are found in
# /usr/lib/postgresql/15/bin, then `pg_config --bindir`, then PATH; without
# them `start` exits 77 (the ctest fixture reports it skipped).
set -euo pipefail

usage() {
  echo "usage: $0 start|stop|uri DIR, or $0 bindir" >&2
  exit 2
}

# The folder holding initdb, pg_ctl and postgres, or nothing.
find_bindir() {
  local d
  for d in /usr/lib/postgresql/15/bin "$(pg_config --bindir 2>/dev/null || true)" \
           "$(dirname "$(command -v pg_ctl 2>/dev/null || echo /nonexistent/x)")"; do
    if [ -n "$d" ] && [ -x "$d/initdb" ] && [ -x "$d/pg_ctl" ] && [ -x "$d/postgres" ]; then
      echo "$d"
      return 0
    fi
  done
  return 1
}

[ $# -ge 1 ] || usage
cmd=$1
if [ "$cmd" = bindir ]; then
  find_bindir
  exit $?
fi
[ $# -eq 2 ] || usage
mkdir -p "$2"
dir=$(cd "$2" && pwd)
data=$dir/data
uri="postgresql://verbd@/postgres?host=$dir"

# The socket path (DIR/.s.PGSQL.5432) must fit in sun_path (107 bytes).
if [ $((${#dir} + 15)) -gt 107 ]; then
  echo "pg_cluster: $dir is too long a path for the server's Unix socket (at most 92 characters)" >&2
  exit 1
fi

# Runs a server binary as the cluster's owner: `postgres` when we are root.
as_owner() {
  if [ "$(id -u)" -eq 0 ]; then
    runuser -u postgres -- "$@"
  else
    "$@"
  fi
}

# The postmaster's pid from DIR/data/postmaster.pid, or nothing.
postmaster_pid() {
  [ -f "$data/postmaster.pid" ] && head -n 1 "$data/postmaster.pid" 2>/dev/null || true
}

# Whether process `pid` runs (a zombie, dead but not yet reaped, does not).
alive() {
  kill -0 "$1" 2>/dev/null || return 1
  local state
  state=$(sed -n 's/^State:[[:space:]]*\([A-Z]\).*/\1/p' "/proc/$1/status" 2>/dev/null || true)
  [ "$state" != Z ] && [ -n "$state" ]
}

# Stops whatever cluster runs in DIR/data and waits until its postmaster is gone.
stop_cluster() {
  local bin=$1 pid
  pid=$(postmaster_pid)
  # Nothing runs, or the pid was reused by another program.
  [ -n "$pid" ] && alive "$pid" && grep -qx postgres "/proc/$pid/comm" 2>/dev/null || return 0
  if [ -n "$bin" ]; then
    as_owner "$bin/pg_ctl" -D "$data" -m immediate -w -t 30 stop >/dev/null 2>&1 || true
  fi
  # pg_ctl cannot stop a postmaster whose pid file it cannot read (or
  # without binaries): signal it directly, then wait.
  if alive "$pid"; then
    kill -QUIT "$pid" 2>/dev/null || true
  fi
  for _ in $(seq 1 300); do
    alive "$pid" || return 0
    sleep 0.1
  done
  kill -KILL "$pid" 2>/dev/null || true
  sleep 0.2
  if alive "$pid"; then
    echo "pg_cluster: the postmaster $pid of $data does not stop" >&2
    return 1
  fi
}

case "$cmd" in
  uri)
    echo "$uri"
    ;;
  start)
    if ! bin=$(find_bindir); then
      echo "pg_cluster: PostgreSQL server binaries (initdb, pg_ctl, postgres) not found in" \
           "/usr/lib/postgresql/15/bin, pg_config --bindir or PATH: the PostgreSQL test variants skip." \
           "deploy/install-deps.sh installs them (Debian packages postgresql, libpq-dev)." >&2
      exit 77
    fi
    # A stale cluster of an earlier run: stopped and replaced.
    stop_cluster "$bin"
    rm -rf "$data" "$dir"/.s.PGSQL.*
    if [ "$(id -u)" -eq 0 ]; then
      if ! id postgres >/dev/null 2>&1; then
        echo "pg_cluster: running as root and there is no 'postgres' system user to run the server as" >&2
        exit 1
      fi
      chown postgres "$dir"
      if ! runuser -u postgres -- test -w "$dir"; then
        echo "pg_cluster: the postgres user cannot write $dir (a parent folder is closed to it)" >&2
        exit 1
      fi
    fi
    if ! as_owner "$bin/initdb" -D "$data" -A trust -U verbd --no-sync -E UTF8 --locale=C \
         >"$dir/initdb.log" 2>&1; then
      cat "$dir/initdb.log" >&2
      echo "pg_cluster: initdb failed" >&2
      exit 1
    fi
    # listen_addresses='': the Unix socket in DIR only. max_connections
    # covers ctest -j 2 running integration daemons and stores at once.
    if ! as_owner "$bin/pg_ctl" -D "$data" -l "$dir/server.log" -w -t 60 start \
         -o "-k $dir -c listen_addresses= -c fsync=off -c synchronous_commit=off -c full_page_writes=off -c max_connections=300" \
         >/dev/null; then
      cat "$dir/server.log" >&2 || true
      echo "pg_cluster: the server did not start" >&2
      exit 1
    fi
    # Ready: it accepts a connection on its socket.
    for _ in $(seq 1 100); do
      if as_owner "$bin/pg_isready" -q -h "$dir" -U verbd -d postgres 2>/dev/null \
         || "$bin/pg_isready" -q -h "$dir" -U verbd -d postgres 2>/dev/null; then
        echo "$uri"
        exit 0
      fi
      sleep 0.1
    done
    echo "pg_cluster: the server in $data does not accept connections" >&2
    exit 1
    ;;
  stop)
    bin=$(find_bindir || true)
    # What the server cost the run: its CPU time, the backends it reaped
    # included (it is no child of ctest, so ctest's own times miss it).
    pid=$(postmaster_pid)
    if [ -n "$pid" ] && [ -r "/proc/$pid/stat" ]; then
      awk -v tck="$(getconf CLK_TCK)" '{ sub(/^.*\) /, ""); printf "pg_cluster: server CPU user=%.2fs sys=%.2fs\n", ($12 + $14) / tck, ($13 + $15) / tck }' "/proc/$pid/stat"
    fi
    stop_cluster "$bin"
    rm -rf "$data" "$dir"/.s.PGSQL.*
    ;;
  *)
    usage
    ;;
esac
