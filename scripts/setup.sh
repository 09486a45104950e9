#!/usr/bin/env bash
# Installs the Debian 12 packages ssdo builds, tests and benchmarks with (the benchmarks'
# plots need matplotlib, end_to_end.sh needs /usr/bin/time, the farm tests' venv
# python3-venv, the Python test strace). Quiet and quick when they are all there
# already (no apt-get at all then). Needs root (or sudo) otherwise.
set -euo pipefail
PACKAGES=(
  cmake ninja-build g++ pkg-config
  libopenimageio-dev openimageio-tools libopenexr-dev libdeflate-dev
  libopencolorio-dev opencolorio-tools
  libembree-dev libglm-dev libtbb-dev
  libgtest-dev libbenchmark-dev
  python3-openimageio python3-numpy python3-dev pybind11-dev nlohmann-json3-dev
  python3-matplotlib time python3-venv strace
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
