#!/usr/bin/env bash
# Builds the .deb (generic x86-64 code, no -march=native), installs it with apt, checks that both
# executables, the desktop entry and the icon are installed and that parallax-cli runs, then
# removes the package again.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${DEB_BUILD_DIR:-build-deb}
# ccache keys relative to the source tree (as build.sh): a clone elsewhere (CI's) hits the cache.
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}
if [ ! -f "$BUILD/build.ninja" ]; then
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPARALLAX_NATIVE=OFF -DPARALLAX_BUILD_TESTS=OFF
fi
cmake --build "$BUILD" -j "$(nproc)"
rm -f "$BUILD"/parallax_*.deb
(cd "$BUILD" && cpack -G DEB >/dev/null)
DEB=$(ls "$BUILD"/parallax_*.deb)
echo "package: $DEB"
dpkg-deb -f "$DEB" Depends | tr ',' '\n' | sed 's/^ */  depends: /' | head -40
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get install -y -qq "./$DEB" >/dev/null
trap '$SUDO apt-get remove -y -qq parallax >/dev/null || true' EXIT
test -x /usr/bin/parallax-cli
test -x /usr/bin/parallax
test -f /usr/share/applications/parallax.desktop
test -f /usr/share/icons/hicolor/scalable/apps/parallax.svg
test -f /usr/lib/parallax/libparallax_open3d.so
test -x /usr/lib/parallax/parallax-render
test -f /usr/lib/parallax/libparallax_wls.so
# The installed CLI finds its meshing module (/usr/lib/parallax) and meshes a sphere of points.
tmp=$(mktemp -d); trap '$SUDO apt-get remove -y -qq parallax >/dev/null || true; rm -rf "$tmp"' EXIT
python3 - "$tmp/sphere.ply" <<'PY'
import math, sys
pts = []
for i in range(2000):  # a Fibonacci sphere: points and outward normals
    z = 1 - 2 * (i + 0.5) / 2000; r = math.sqrt(1 - z * z); a = i * math.pi * (3 - math.sqrt(5))
    pts.append((r * math.cos(a), r * math.sin(a), z))
with open(sys.argv[1], "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\nend_header\n" % len(pts))
    for p in pts: f.write("%f %f %f %f %f %f\n" % (p + p))
PY
/usr/bin/parallax-cli mesh-cloud "$tmp/sphere.ply" --out "$tmp/sphere_mesh.ply" --mesh.depth 6 -q
test -s "$tmp/sphere_mesh.ply"
# ... and its offscreen renderer (/usr/lib/parallax/parallax-render), which draws that mesh.
/usr/bin/parallax-cli render "$tmp/sphere_mesh.ply" --out "$tmp/sphere.png" --size 128x96
test -s "$tmp/sphere.png"
version=$(/usr/bin/parallax-cli --version)
echo "installed: $version"
case "$version" in
  "parallax-cli "*) echo "deb-test: ok" ;;
  *) echo "deb-test: unexpected version output"; exit 1 ;;
esac
