#!/usr/bin/env bash
# Installs every Debian 12 package wonder builds, tests and runs with (see the README's table).
set -euo pipefail
packages=(
  build-essential cmake clang-format-16
  libeigen3-dev libembree-dev libtbb-dev
  doctest-dev libbenchmark-dev libcli11-dev
  libyaml-cpp-dev nlohmann-json3-dev libpugixml-dev libpng-dev
  libopenmpi-dev openmpi-bin
  libzmq3-dev cppzmq-dev
)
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
