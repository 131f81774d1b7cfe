#!/usr/bin/env bash
# One-time set-up, skipped in seconds when already done:
#   1. Debian packages: LIGGGHTS, OpenFOAM v1912, Open MPI, and Chromium (the tests open report.html in it);
#   2. a virtual environment .venv with the orchestrator and its dependencies;
#   3. (when present) the project's OpenFOAM application, built with wmake.
# Re-run safely at any time; it redoes only what is missing or out of date.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
VENV="$ROOT/.venv"
STAMP="$VENV/.sandstorm-installed"

say() { printf '[setup] %s\n' "$*"; }

need_debs=()
for pkg in liggghts libliggghts-dev openfoam openmpi-bin chromium; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need_debs+=("$pkg")
done
if [ ${#need_debs[@]} -gt 0 ]; then
  say "installing Debian packages: ${need_debs[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_debs[@]}" >/dev/null
fi

want=$(cat pyproject.toml | sha256sum | cut -c1-16)
if [ ! -x "$VENV/bin/python" ] || [ "$(cat "$STAMP" 2>/dev/null)" != "$want" ]; then
  say "creating the Python environment in .venv"
  PY=${PYTHON:-python3}
  "$PY" -m venv "$VENV"
  PIPLOG="$VENV/pip-install.log"
  if ! { "$VENV/bin/python" -m pip install -q --upgrade pip && "$VENV/bin/python" -m pip install -q -e ".[test]"; } \
      > "$PIPLOG" 2>&1; then
    say "pip install failed; last lines of $PIPLOG:"
    tail -n 30 "$PIPLOG"
    exit 1
  fi
  echo "$want" > "$STAMP"
fi

if [ -x "$ROOT/scripts/build-openfoam-app.sh" ]; then
  "$ROOT/scripts/build-openfoam-app.sh"
fi
say "ready"
