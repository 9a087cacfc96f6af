#!/usr/bin/env bash
# Installs the build and test dependencies from Debian's packages. Idempotent: a machine that
# already has them all skips apt entirely. Fails loudly (non-zero exit, apt's log on stderr).
# --fuzz adds the fuzzing toolchain (clang 16, its sanitizer runtimes, libFuzzer and
# llvm-symbolizer) that only ci/fuzz.sh needs; the other jobs never install it. --browser adds
# Debian's chromium and a font for the browser test of report.html
# (tests/integration/test_browser.cpp); --slurm adds Slurm and munge for the one-node cluster of
# the matrix's Slurm test (tests/integration/slurm_matrix.sh); --onnx adds Debian's python3-onnx
# and numpy for the LPIPS test, which writes a tiny ONNX network (tests/eval/test_lpips.py);
# --python adds pybind11, Python's headers, numpy and pytest for the Python module and its
# pytest suite (python/, docs/python.md). ci/test.sh passes all of them but --fuzz, ci/demo.sh none.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git python3
  libeigen3-dev libopencv-dev libcgal-dev libembree-dev libnanoflann-dev
  libbenchmark-dev libopenexr-dev libgtest-dev libgmock-dev googletest
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libtbb-dev
)
for arg in "$@"; do
  case "$arg" in
    --fuzz) packages+=(clang-16 libclang-rt-16-dev libfuzzer-16-dev llvm-16) ;;
    --browser) packages+=(chromium fonts-dejavu-core) ;;
    --slurm) packages+=(slurm-wlm munge) ;;
    --onnx) packages+=(python3-onnx python3-numpy) ;;
    --python) packages+=(pybind11-dev python3-dev python3-numpy python3-pytest) ;;
    *) echo "install-deps: unknown argument '$arg' (expected --fuzz, --browser, --slurm, --onnx, --python or nothing)" >&2
       exit 1 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
log=$(mktemp)
if ! { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq \
       --no-install-recommends "${missing[@]}"; } >"$log" 2>&1; then
  cat "$log" >&2
  echo "install-deps: apt-get failed (log above)" >&2
  exit 1
fi
rm -f "$log"
echo "install-deps: done"
