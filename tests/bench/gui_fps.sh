#!/usr/bin/env bash
# Viewport speed (issue 8): the GUI opens a project under Xvfb and turns its dense cloud, its mesh
# and its textured model once around, each rendered to completion; frames per second still (the
# whole scene) and while turning (big scenes drawn as their subsample of at most 100 k points).
# Xvfb renders in software (Mesa llvmpipe), the slowest case: a GPU desktop is many times faster.
#   usage: tests/bench/gui_fps.sh PROJECT [FRAMES]   (a project with dense, mesh and texture, e.g. fountain-P11)
set -euo pipefail
cd "$(dirname "$0")/../.."
P=${1:?usage: tests/bench/gui_fps.sh PROJECT [FRAMES]}
FRAMES=${2:-36}
GUI=$(realpath "${PARALLAX_GUI:-build/app/parallax}")
[ -x "$GUI" ] || packaging/build.sh
echo "renderer: $(xvfb-run -a glxinfo -B 2>/dev/null | grep -m1 'OpenGL renderer' || echo 'unknown (glxinfo missing)')"
xvfb-run -a -s "-screen 0 1600x1200x24" "$GUI" --measure-fps "$FRAMES" "$P" 2>&1 | grep '^fps'
