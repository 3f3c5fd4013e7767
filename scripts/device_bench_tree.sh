#!/usr/bin/env bash
# On the GPU machine: build only sph_bench from another source tree (an earlier commit, exported with
# `git archive`, to compare against in the same session) and run it. Output to $OUT/bench_NAME.txt.
# Usage: bash scripts/device_bench_tree.sh SOURCE_DIR NAME [sph_bench args...]
set -uo pipefail
src=$1 name=$2
shift 2
out=${OUT:-$PWD/device_out}
build=/tmp/rainflood-bench-$name
cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DRAINFLOOD_WITH_GIS=OFF -DRAINFLOOD_WITH_VIEWER=OFF \
      -DRAINFLOOD_WITH_CUDA=ON > "$build.configure.log" 2>&1 || { tail -20 "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" --target sph_bench > "$build.build.log" 2>&1 || { grep -E "error" "$build.build.log" | head -20; exit 1; }
echo "== $name: built from $src"
"$build/tests/bench/sph_bench" "$@" 2>&1 | tee "$out/bench_$name.txt"
