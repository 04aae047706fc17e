#!/usr/bin/env bash
# Installs exactly what hgp's build, tests and demo need from Debian 12 packages, and the
# Python client's virtual environment.
# Idempotent: installs only what is missing. Needs root (or sudo).
set -euo pipefail
PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libceres-dev libsvm-dev
  liblcm-dev liblcm-bin libglib2.0-dev
  libmujoco-dev catch2 nlohmann-json3-dev
  python3 python3-numpy python3-sklearn python3-matplotlib python3-venv dpkg-dev
  iproute2 util-linux
  clang libclang-rt-14-dev
  ccache
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#PACKAGES[@]} packages present"
else
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The Python client's tests and example: LCM's Python module (PyPI; Debian 12 has none) in a
# virtual environment beside the checkout, over Debian's python3 and numpy.
VENV=${HGP_PYTHON_VENV:-"$(cd "$(dirname "$0")/.." && pwd)/.venv"}
if ! "$VENV/bin/python" -c "import lcm, numpy" 2>/dev/null; then
  echo "deps: making $VENV with LCM's Python module"
  /usr/bin/python3 -m venv --system-site-packages "$VENV"
  "$VENV/bin/pip" install --quiet --disable-pip-version-check "lcm==1.5.*"
fi
