#!/usr/bin/env bash
# Installs every Debian 12 package wonder builds, tests and runs with (see the README's table).
#   bash scripts/install-deps.sh          what the build, the tests and the programs need
#   bash scripts/install-deps.sh --fuzz   that and clang 16 with libFuzzer (scripts/fuzz.sh)
set -euo pipefail
packages=(
  build-essential cmake clang-format-16 clang-16
  libeigen3-dev libembree-dev libtbb-dev
  doctest-dev libbenchmark-dev libcli11-dev
  libyaml-cpp-dev nlohmann-json3-dev libpugixml-dev libpng-dev
  libopenmpi-dev openmpi-bin
  libzmq3-dev cppzmq-dev
)
if [ "${1:-}" = "--fuzz" ]; then
  # libFuzzer's and the sanitizers' runtimes for clang 16 live in libclang-rt-16-dev.
  packages+=(libfuzzer-16-dev libclang-rt-16-dev)
fi
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" \
    || missing+=("$package")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=(sudo)
fi
echo "installing: ${missing[*]}"
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
