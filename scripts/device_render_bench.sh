#!/usr/bin/env bash
# On the GPU machine (no GDAL, GL or libpng headers installed): build the viewer headless (no GLFW)
# with the CUDA backends, run viewer_tests on NVIDIA's EGL and the render benchmark. It needs .gl/
# carried, made here once:
#   .gl/debs:    apt-get download libvulkan1 libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2
#   .gl/sysroot: dpkg -x of libgl-dev libegl-dev libglx-dev libopengl-dev libglvnd-dev libpng-dev
#                libpng16-16 zlib1g-dev (headers, and libpng16.a linked statically)
# Usage: bash scripts/device_render_bench.sh [render_bench args...]; output to $OUT.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${OUT:-$root/device_out}
mkdir -p "$out"
for f in "$root"/.gl/debs/*.deb; do dpkg -x "$f" /; done
ldconfig
export __EGL_VENDOR_LIBRARY_FILENAMES=${__EGL_VENDOR_LIBRARY_FILENAMES:-/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json}
S=$root/.gl/sysroot/usr
L=/usr/lib/x86_64-linux-gnu
build=/tmp/rainflood-render-build
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DRAINFLOOD_WITH_GIS=OFF -DRAINFLOOD_WITH_CUDA=ON \
  -DRAINFLOOD_WARNINGS_AS_ERRORS=ON -DRAINFLOOD_WITH_VIEWER=ON -DRAINFLOOD_VIEWER_HEADLESS_ONLY=ON \
  -DOPENGL_INCLUDE_DIR="$S/include" -DOPENGL_EGL_INCLUDE_DIR="$S/include" -DOPENGL_opengl_LIBRARY=$L/libOpenGL.so.0 \
  -DOPENGL_egl_LIBRARY=$L/libEGL.so.1 -DOPENGL_glx_LIBRARY=$L/libGLX.so.0 -DOPENGL_gl_LIBRARY=$L/libGL.so.1 \
  -DPNG_LIBRARY="$S/lib/x86_64-linux-gnu/libpng16.a" -DPNG_PNG_INCLUDE_DIR="$S/include" -DZLIB_LIBRARY=$L/libz.so.1 \
  -DZLIB_INCLUDE_DIR="$S/include" > "$out/configure.log" 2>&1 || { tail -30 "$out/configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" --target render_bench viewer_tests > "$build.log" 2>&1 || { grep -E "error" "$build.log" | head -20; exit 1; }
"$build/tests/viewer_tests" 2>&1 | tail -3
"$build/tests/bench/render_bench" "$@" 2>&1 | tee "$out/render_bench.txt"
