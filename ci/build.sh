#!/usr/bin/env bash
# Configures and builds into BUILD_DIR (default build/) with Ninja and ccache. Extra arguments go
# to cmake's configure step, e.g. ci/build.sh -DUNISLAM_SANITIZE=ON. TARGET builds the named
# targets (space-separated, with what they need) instead of the whole tree.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
jobs=${JOBS:-2}
export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/ccache}
export CCACHE_BASEDIR=$root
export CCACHE_MAXSIZE=${CCACHE_MAXSIZE:-5G}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-Release} "$@" >/dev/null
# shellcheck disable=SC2086  # TARGET is a word list
cmake --build "$build" -j "$jobs" ${TARGET:+--target $TARGET}
