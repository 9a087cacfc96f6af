#!/usr/bin/env bash
# The README's test command: installs dependencies, builds (tests and benchmarks, warnings as
# errors) and runs the whole ctest suite: unit, integration and slurm (ctest runs every label).
# Chromium (install-deps.sh --browser, for the browser test of report.html) and Slurm with munge
# (--slurm, for the matrix's one-node cluster test), python3-onnx (--onnx, for the LPIPS test) and
# pybind11 with numpy and pytest (--python, for the Python module and its tests, label python)
# come in only here. UNISLAM_CI=1: the LPIPS test fails, rather than skips, without python3-onnx.
# The module is left in BUILD_DIR/python, and a .pth file in python3's user site folder names that
# folder (as an editable install does), so that afterwards `python3 -c "import unislam"` works
# from anywhere (docs/python.md); checked last.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/ci/install-deps.sh" --browser --slurm --onnx --python
export UNISLAM_CI=1
"$root/ci/check-doc-citations.sh" --self-test  # before the build: a bad citation fails fast
"$root/ci/check-doc-citations.sh"
export BUILD_DIR=${BUILD_DIR:-$root/build}
# Absolute: the .pth file below names it, and python resolves a relative entry against the site folder.
BUILD_DIR=$(realpath -m "$BUILD_DIR")
"$root/ci/build.sh" -DUNISLAM_BUILD_TESTS=ON -DUNISLAM_BUILD_BENCHMARKS=ON -DUNISLAM_WERROR=ON \
  -DUNISLAM_BUILD_PYTHON=ON
cd "$BUILD_DIR"
ctest --output-on-failure -j "${JOBS:-2}" --timeout 900
for py in python3 /usr/bin/python3; do
  command -v "$py" >/dev/null || continue
  site=$("$py" -c "import site; print(site.getusersitepackages())")
  mkdir -p "$site"
  echo "$BUILD_DIR/python" > "$site/unislam-build.pth"
done
(cd / && python3 -c "import unislam; print('python module: unislam', unislam.__version__, 'from', unislam.__file__)")
