#!/usr/bin/env bash
# Idempotent installer of the Debian 12 packages riwslam needs to build and test.
# Installs only what is missing; uses sudo when not run as root.
#   bash cmake/install_deps.sh        everything: libraries, CLI, tests, benchmarks, sanitizer job
#   bash cmake/install_deps.sh cli    what the libraries and the CLI need (the demo)
set -euo pipefail
MODE=${1:-all}
PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libceres-dev libpcl-dev libopencv-dev liboctomap-dev
  libembree-dev libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev
  libtbb-dev libopenmpi-dev libpng-dev
)
case "$MODE" in
  all) PACKAGES+=(
         libgtest-dev libgmock-dev libbenchmark-dev
         clang libclang-rt-14-dev   # the sanitizer and fuzzing job (.ci/sanitize)
         libnanoflann-dev           # bench_spatial compares the k-d tree with nanoflann
       ) ;;
  cli) ;;
  *) echo "install_deps: unknown mode '$MODE' (all or cli)" >&2; exit 2 ;;
esac
# LibTorch (CPU) for riw::riwnet; RIW_WITH_TORCH=0 skips it (the SLAM library never needs it).
if [[ "${RIW_WITH_TORCH:-1}" != "0" ]]; then PACKAGES+=(libtorch-dev); fi
missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
