#!/usr/bin/env bash
# Installs the build dependencies from Debian packages (Debian 12), and the
# pinned npm packages of the JavaScript checks (tools/js: glTF-Validator,
# three.js, draco3d) from tools/js/package-lock.json. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
pkgs=(build-essential cmake ninja-build pkg-config
      libeigen3-dev libdraco-dev draco libtinygltf-dev libzstd-dev zstd
      doctest-dev libcli11-dev nlohmann-json3-dev libxxhash-dev)
# Node.js for the export checks: Debian's, unless a node is already there.
command -v node >/dev/null 2>&1 || pkgs+=(nodejs)
command -v npm >/dev/null 2>&1 || pkgs+=(npm)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
# npm ci installs exactly the lock file's versions; only when missing or stale.
if [ ! -f tools/js/node_modules/.package-lock.json ] ||
   [ tools/js/package-lock.json -nt tools/js/node_modules/.package-lock.json ]; then
  npm ci --prefix tools/js --no-audit --no-fund --loglevel=error
fi
