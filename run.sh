#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine.  Each command first sets up
# what is missing (apt packages, the venv, the project in it) and installs
# nothing on a second run.
#
#   ./run.sh study [NAME] [ARGS]   set up, then run a verification study (default: the main one)
#   ./run.sh test [PYTEST ARGS]    set up, then run the whole test suite
#   ./run.sh setup                 only set up
set -euo pipefail
cd "$(dirname "$0")"

# libopenblas0-pthread: an optimized BLAS for numpy (3-5x faster element tangents than netlib).
APT_PACKAGES=(python3-dolfinx python3-gmsh python3-venv libopenblas0-pthread python3-numba)
VENV=.venv

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

ensure_apt() {
    local missing=()
    for pkg in "${APT_PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
    done
    if [ ${#missing[@]} -gt 0 ]; then
        echo "run.sh: installing ${missing[*]} (apt)"
        as_root apt-get update -qq
        DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "${missing[@]}"
    fi
}

ensure_venv() {
    [ -x "$VENV/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$VENV"
    # The stamp is the hash of what decides the installation.
    local stamp
    stamp=$(cat pyproject.toml run.sh | sha256sum | cut -c1-16)
    if [ "$(cat "$VENV/.installed" 2>/dev/null)" != "$stamp" ]; then
        echo "run.sh: installing the project into $VENV (pip)"
        # numpy and scipy stay Debian's: dolfinx was built against them.
        "$VENV/bin/python" - > "$VENV/constraints.txt" <<'PY'
import numpy, scipy
print(f"numpy=={numpy.__version__}\nscipy=={scipy.__version__}")
PY
        "$VENV/bin/python" -m pip install -q --disable-pip-version-check \
            -c "$VENV/constraints.txt" -e ".[studies,test]"
        echo "$stamp" > "$VENV/.installed"
    fi
}

command=${1:-help}
[ $# -gt 0 ] && shift
case "$command" in
    setup) ensure_apt; ensure_venv ;;
    study) ensure_apt; ensure_venv; exec "$VENV/bin/python" -m studies "${@:-main}" ;;
    test)  ensure_apt; ensure_venv; exec "$VENV/bin/python" -m pytest "$@" ;;
    *) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
esac
