#!/usr/bin/env bash
# Installs every package Pelt needs to build, test and run, from Debian's archive, and the packages named
# as arguments (scripts/fuzz.sh adds clang's). Idempotent: packages already present are left alone; nothing
# is downloaded from elsewhere.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # Vulkan: headers, loader, Mesa's software device (lavapipe), validation layers, shader compiler
  libvulkan-dev libvulkan1 mesa-vulkan-drivers vulkan-validationlayers vulkan-tools
  glslang-tools spirv-tools
  # libraries
  libglm-dev libglfw3-dev libopenimageio-dev openimageio-tools libtinygltf-dev nlohmann-json3-dev
  libdraco-dev libmeshoptimizer-dev
  libgtest-dev libgmock-dev libbenchmark-dev libssl-dev libcli11-dev
  # windowed tests and plots
  xvfb xauth python3 python3-matplotlib
  # formatting
  clang-format
  "$@"
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=()
if [ "$(id -u)" != 0 ]; then
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
