#!/usr/bin/env bash
# HERE, after building: the device kit (.devkit, ../shared/device-kit/make-kit.sh) of the
# programs the GPU runs use — lfcvr, the viewer (lfcvr-view) and its test, the CUDA tests —
# stripped, with the programs packed as bin.tar.xz and ICU's data library and Z3 replaced
# by stubs (below), so that kit, golgi (.devdata) and the tree fit the 64 MiB a
# device call carries. Then: run(carry [".devkit", ".devdata"]) of scripts/gpu/engine-run.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
bins=$(mktemp -d)
cp "$build"/app/lfcvr "$bins"/
# LEAN=1: no viewer programs (depth-run.sh and engine-run.sh do not use them), so that kit
# and tree stay under the 64 MiB a device call carries.
viewer="$build/app/lfcvr-view $build/tests/viewer/viewer_viewer_test"
[ "${LEAN:-0}" = 1 ] && viewer=""
for f in $viewer "$build"/tests/cuda/cuda_*_test; do
  [ -x "$f" ] && cp "$f" "$bins"/
done
strip "$bins"/*
bash ../shared/device-kit/make-kit.sh .devkit "$bins"/* >/dev/null
rm -rf "$bins"
if tar -tJf .devkit/runtime.tar.xz | grep -c 'lib/libicudata.so' >/dev/null; then
  rt=$(mktemp -d)
  tar -C "$rt" -xJf .devkit/runtime.tar.xz
  for lib in "$rt"/lib/libicudata.so.*; do
    g++ -shared -fPIC -O2 -o "$lib" -Wl,-soname,"$(basename "$lib")" scripts/gpu/icudata_stub.cpp
  done
  tar -C "$rt" -cf - $(cd "$rt" && ls) | xz -9 -T2 >.devkit/runtime.tar.xz
  rm -rf "$rt"
fi
# Z3 (7 MB) is linked by LLVM, which Mesa's DRI driver links, which Xvfb needs for GLX;
# LLVM calls Z3 only from an SMT solver nothing here uses. The NVIDIA driver renders, and
# Xvfb loads a driver whose Z3 calls never happen: an empty libz3 in its place.
for deb in .devkit/debs/libz3-4_*.deb; do
  [ -f "$deb" ] || continue
  pkg=$(mktemp -d)
  mkdir -p "$pkg/DEBIAN" "$pkg/usr/lib/x86_64-linux-gnu"
  printf 'Package: libz3-4\nVersion: 0-lfcvr-stub\nArchitecture: amd64\nMaintainer: lfcvr\nDescription: empty stand-in\n' >"$pkg/DEBIAN/control"
  echo 'extern "C" void lfcvr_z3_stub() {}' | g++ -x c++ -shared -fPIC -o "$pkg/usr/lib/x86_64-linux-gnu/libz3.so.4" -Wl,-soname,libz3.so.4 -
  rm -f "$deb"
  dpkg-deb -Zxz -b "$pkg" .devkit/debs/libz3-4_stub_amd64.deb >/dev/null
  rm -rf "$pkg"
done
tar -C .devkit -cf - bin | xz -9 -T2 >.devkit/bin.tar.xz
rm -rf .devkit/bin
mkdir -p .devdata
golgi=../shared/data/stacks/xyz_calibrated_16bit__golgi_bfa.tif
[ -f .devdata/golgi.tif ] || { [ -f "$golgi" ] && cp "$golgi" .devdata/golgi.tif; }
du -sh .devkit .devdata
