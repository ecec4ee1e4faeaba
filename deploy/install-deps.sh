#!/usr/bin/env bash
# Installs every Debian 12 package modeshaper needs to build, test and run.
# Idempotent: re-running it only installs what is missing. Needs root (or sudo).
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build pkg-config git ca-certificates
  # numerics
  libeigen3-dev coinor-libipopt-dev libsuitesparse-dev libnlopt-cxx-dev libsundials-dev
  # io, hashing, storage
  nlohmann-json3-dev libssl-dev libsqlite3-dev
  # DDS (Fast DDS + code generator; Cyclone DDS for interop tests)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools cyclonedds-dev cyclonedds-tools
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # schema validation, baselines, plots
  python3 python3-jsonschema python3-numpy python3-scipy python3-matplotlib
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
else
  echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if ! command -v cargo >/dev/null 2>&1; then
  if [ -x "$HOME/.cargo/bin/cargo" ]; then
    echo "install-deps: cargo found in ~/.cargo/bin (add it to PATH)"
  else
    echo "install-deps: cargo not found; install a Rust toolchain with rustup first" >&2
    exit 1
  fi
fi
