#!/usr/bin/env bash
# terrell's one-step set-up and runner for a fresh Debian/Ubuntu machine with python3.
#   ./run.sh demo [terrell demo options]   render the paper's figures into demo-output/
#   ./run.sh test [pytest options]         lint and run the test suite (docs build included)
#   ./run.sh docs [sphinx options]         build the documentation into docs/_build/html/
#   ./run.sh fuzz [pytest options]         the long profile of the scene-file fuzz test
# It installs what is missing: Mesa's EGL/OpenGL drivers (apt-get, as root or via sudo), a
# virtual environment in .venv and terrell with its dependencies (pip, editable).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

die() { echo "run.sh: $*" >&2; exit 1; }

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
        die "need root (or sudo) to run: $*"; fi
}

apt_install() {
    command -v apt-get >/dev/null || die "missing system packages ($*) and no apt-get; install them by hand"
    echo "run.sh: installing Debian packages: $*" >&2
    as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$@" >/dev/null
}

have_lib() { /sbin/ldconfig -p 2>/dev/null | grep -q "$1" || ldconfig -p 2>/dev/null | grep -q "$1"; }

have_swrast() {  # llvmpipe's driver, wherever Debian's multiarch put it
    for f in /usr/lib/*/dri/swrast_dri.so /usr/lib/dri/swrast_dri.so; do [ -e "$f" ] && return 0; done
    return 1
}

# 1. Mesa: EGL for headless contexts, llvmpipe (in libgl1-mesa-dri) where there is no GPU.
missing=()
have_lib 'libEGL.so.1' || missing+=(libegl1)
have_lib 'libEGL_mesa.so.0' || missing+=(libegl-mesa0)
have_lib 'libGL.so.1' || missing+=(libgl1)
have_swrast || missing+=(libgl1-mesa-dri)
[ ${#missing[@]} -eq 0 ] || apt_install "${missing[@]}"
# The viewer's tests: an X server of their own and key events (terrell view, docs/viewer.md).
missing=()
command -v Xvfb >/dev/null || missing+=(xvfb)
command -v xdotool >/dev/null || missing+=(xdotool)
[ ${#missing[@]} -eq 0 ] || apt_install "${missing[@]}"

# 2. A virtual environment (Debian splits venv support into python3-venv).
PY=${PYTHON:-python3}
command -v "$PY" >/dev/null || die "python3 not found"
if [ ! -x .venv/bin/python ]; then
    if ! "$PY" -m venv .venv >/dev/null 2>&1; then
        rm -rf .venv
        apt_install python3-venv
        "$PY" -m venv .venv
    fi
fi

# 3. terrell and its dependencies, reinstalled when pyproject.toml changes.
stamp=.venv/.terrell-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    .venv/bin/python -m pip install -q --disable-pip-version-check --upgrade pip >/dev/null
    .venv/bin/python -m pip install -q --disable-pip-version-check -e '.[test,video,docs,viewer,notebook,cluster]'
    touch "$stamp"
fi

cmd=${1:-}
[ $# -gt 0 ] && shift
case "$cmd" in
    demo)
        exec .venv/bin/terrell demo "$@" ;;
    test)
        .venv/bin/ruff check .
        .venv/bin/ruff format --check .
        exec .venv/bin/python -m pytest -q "$@" ;;
    docs)
        .venv/bin/python -m sphinx -W --keep-going -q -b html docs docs/_build/html "$@"
        echo "run.sh: documentation in docs/_build/html/index.html" ;;
    fuzz)
        exec .venv/bin/python -m pytest -q -m fuzz_long tests/test_fuzz.py "$@" ;;
    *)
        die "usage: ./run.sh demo|test|docs|fuzz [options]" ;;
esac
