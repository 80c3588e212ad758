#!/usr/bin/env bash
# Installs the Debian 12 packages verbd needs to build, test and benchmark,
# and only those that are missing. Idempotent: a second run installs nothing.
# Run as root (or with sudo available). Nothing is downloaded but Debian packages.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git ca-certificates
  libeigen3-dev libbox2d-dev libcpp-httplib-dev nlohmann-json3-dev
  libsqlite3-dev sqlite3 libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libyaml-cpp-dev libspdlog-dev libfmt-dev
  libssl-dev zlib1g-dev libbrotli-dev
  graphviz wrk curl jq python3
  python3-venv  # the Python client's offline install test (a venv with pip, clients/python)
  nginx
)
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
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
