#!/usr/bin/env bash
# Installs the Debian 12 packages in scripts/debian-packages.txt that are missing,
# then configures and builds rainflood in Release under build/.
# Usage (as root on Debian 12): bash scripts/setup.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build_dir=${RAINFLOOD_BUILD_DIR:-$root/build}

mapfile -t wanted < <(grep -v '^\s*#' "$here/debian-packages.txt" | sed '/^\s*$/d')
missing=()
for pkg in "${wanted[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$pkg")
done
if ((${#missing[@]})); then
  echo "setup: installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "setup: not root and no sudo: install ${missing[*]} by hand" >&2; exit 1; }
    sudo_cmd=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#wanted[@]} Debian packages are present"
fi

extra=()
[[ "${CI:-}" == "true" ]] && extra+=(-DRAINFLOOD_WARNINGS_AS_ERRORS=ON -DRAINFLOOD_WITH_VIEWER=ON)
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "${extra[@]}" ${RAINFLOOD_CMAKE_ARGS:-}
cmake --build "$build_dir" -j "$(nproc)"
echo "setup: built $build_dir/rainflood"
