#!/usr/bin/env bash
# Installs the Debian 12 packages verbd needs to build, test and benchmark,
# and only those that are missing. Idempotent: a second run installs nothing.
# Run as root (or with sudo available). Nothing is downloaded but Debian
# packages and, for the browser tests, the npm packages pinned in
# tests/ui/package-lock.json (installed into tests/ui/node_modules).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git ca-certificates
  libeigen3-dev libbox2d-dev libcpp-httplib-dev nlohmann-json3-dev
  libsqlite3-dev sqlite3 libpq-dev postgresql libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libyaml-cpp-dev libspdlog-dev libfmt-dev
  libssl-dev zlib1g-dev libbrotli-dev
  graphviz wrk curl jq python3
  python3-venv  # the Python client's offline install test (a venv with pip, clients/python)
  nginx
  chromium chromium-driver
)
# Node.js for the browser tests (tests/ui): Debian's nodejs and npm, unless a
# node with npm is installed already (another vendor's nodejs package bundles
# npm and conflicts with Debian's npm package).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi
# `install-deps.sh clang` adds what the sanitizer builds (make asan, make tsan)
# need: the compiler, its sanitizer runtimes and llvm-symbolizer (in llvm-14).
if [ "${1:-}" = "clang" ]; then
  packages+=(clang libclang-rt-14-dev llvm-14)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
  echo "install-deps: done"
fi

# The browser tests' npm packages, exactly as locked; only when a package of
# the lockfile is missing or at another version in tests/ui/node_modules.
ui="$(cd "$(dirname "$0")/.." && pwd)/tests/ui"
locked='const l = require("./package-lock.json");
for (const [p, v] of Object.entries(l.packages)) {
  if (!p) continue;
  try { if (require("./" + p + "/package.json").version !== v.version) process.exit(1); } catch { process.exit(1); }
}'
if [ -f "$ui/package-lock.json" ] && ! (cd "$ui" && node -e "$locked"); then
  echo "install-deps: npm ci in tests/ui (from its package-lock.json)"
  (cd "$ui" && npm ci --no-audit --no-fund --loglevel=error)
fi
