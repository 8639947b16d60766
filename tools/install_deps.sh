#!/usr/bin/env bash
# Installs the build dependencies from Debian packages (Debian 12).
set -euo pipefail
pkgs=(build-essential cmake ninja-build pkg-config
      libeigen3-dev libdraco-dev draco libtinygltf-dev libzstd-dev zstd
      doctest-dev libcli11-dev nlohmann-json3-dev libxxhash-dev)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
