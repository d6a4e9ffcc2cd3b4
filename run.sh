#!/usr/bin/env bash
# The toolkit's front door for people and CI.
#   ./run.sh setup   install the Debian packages in scripts/debian-packages.txt (only missing ones)
#   ./run.sh build   configure and build (Release) into build/
#   ./run.sh test    setup, build, run the whole test suite (ctest)
#   ./run.sh demo    setup, build, run the main job on the built-in defaults (args go to it)
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")"

BUILD_DIR=${SH_BUILD_DIR:-build}
JOBS=${SH_JOBS:-$(nproc)}
PACKAGES_FILE=scripts/debian-packages.txt
# OpenMP threads (libtorch, OpenBLAS) that spin while waiting make 2 training threads ~12x
# slower than 1 when anything else runs (ctest -j, a second job); passive waiting does not
# (measured in docs/training.md). OpenMP reads it before main(), so it is set here.
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}

log() { printf '==> %s\n' "$*" >&2; }

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

packages() { grep -v -e '^[[:space:]]*#' -e '^[[:space:]]*$' "$PACKAGES_FILE"; }

missing_packages() {
  local p
  for p in $(packages); do
    dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q '^install ok installed$' || echo "$p"
  done
}

setup() {
  local missing
  missing=$(missing_packages | tr '\n' ' ')
  if [ -n "${missing// /}" ]; then
    log "installing: $missing"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq --no-install-recommends $missing
  fi
  # libtorch must run on OpenBLAS: the reference BLAS (libblas3) is ~20x slower. Installing
  # libopenblas0-openmp normally wins the alternative; make sure of it.
  local alt=libblas.so.3-$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)
  if ! readlink -f "$(update-alternatives --query "$alt" 2>/dev/null | awk '/^Value:/{print $2}')" | grep -q openblas; then
    local target
    target=$(update-alternatives --list "$alt" 2>/dev/null | grep openblas | head -n 1 || true)
    if [ -n "$target" ]; then
      log "pointing $alt at $target"
      as_root update-alternatives --set "$alt" "$target"
    else
      log "warning: no OpenBLAS alternative for $alt found"
    fi
  fi
}

build() {
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$BUILD_DIR" -j "$JOBS"
}

run_tests() {
  setup
  build
  ctest --test-dir "$BUILD_DIR" -j "$JOBS" --timeout 900 --output-on-failure "$@"
}

demo() {
  setup
  # Only what the demo runs: a fresh machine then builds in minutes, not the whole test suite.
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$BUILD_DIR" -j "$JOBS" --target socialhumanoid socialhumanoid-demo
  "$BUILD_DIR/bin/socialhumanoid" demo "$@"
}

cmd=${1:-help}
[ $# -gt 0 ] && shift
case "$cmd" in
  setup) setup ;;
  build) build ;;
  test) run_tests "$@" ;;
  demo) demo "$@" ;;
  *)
    sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'
    [ "$cmd" = help ] || exit 2
    ;;
esac
