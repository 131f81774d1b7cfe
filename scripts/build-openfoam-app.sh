#!/usr/bin/env bash
# Build the project's OpenFOAM code with wmake: the library of the bed closures
# `libsandTurbulenceModels` (openfoam/sandTurbulenceModels) and the application
# `sandFoam` (openfoam/sandFoam), which is linked with it.
#
# Idempotent and cached: the library goes to $CACHE/lib, the binary to $CACHE/bin
# (it finds the library in ../lib), with a stamp $CACHE/bin/sandFoam.sha256 holding
# the sha256 of both source trees; when the stamp matches and both are there, this
# script exits at once. A stock OpenFOAM solver loads the library with
# `libs ("libsandTurbulenceModels.so");` in controlDict and $CACHE/lib on
# LD_LIBRARY_PATH (orchestrator/gas/profile.py sets it).
#
# Two ways to build:
#   * a full OpenFOAM is sourced (WM_PROJECT_DIR set and wmake on PATH):
#     build against it;
#   * otherwise (Debian packages `openfoam`/`libopenfoam` v1912, which ship no
#     headers and no wmake): fetch Debian's own source package of the same
#     version, build wmake from it, link the include trees (wmakeLnInclude) and
#     build against the installed /usr/lib/lib*.so.
#
# Output is a line or two of "[setup] ..."; the full log is $CACHE/build-openfoam-app.log.
# Environment: XDG_CACHE_HOME (cache root), SANDSTORM_BUILD_JOBS (default 1),
# SANDSTORM_FORCE_BUILD=1 (ignore the stamp).
set -euo pipefail

HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
APP_SRC="$ROOT/openfoam/sandFoam"
CLOSURES_SRC="$ROOT/openfoam/sandTurbulenceModels"
CACHE="${XDG_CACHE_HOME:-$HOME/.cache}/sandstorm"
BIN_DIR="$CACHE/bin"
BIN="$BIN_DIR/sandFoam"
LIB_DIR="$CACHE/lib"
LIBRARY="$LIB_DIR/libsandTurbulenceModels.so"
STAMP="$BIN_DIR/sandFoam.sha256"
LOG="$CACHE/build-openfoam-app.log"
SRC_CACHE="$CACHE/openfoam-src"
JOBS="${SANDSTORM_BUILD_JOBS:-1}"

say() { printf '[setup] %s\n' "$*"; }

if [ ! -d "$APP_SRC" ]; then
  say "no OpenFOAM application source at openfoam/sandFoam; nothing to build"
  exit 0
fi
[ -d "$CLOSURES_SRC" ] || { say "openfoam/sandTurbulenceModels is missing: sandFoam cannot be built without it"; exit 1; }

# sha256 over the names and contents of every source file of one tree
# (orchestrator/gas/profile.py: app_source_hash)
tree_hash() {
  (cd "$1" && find . -type f \( -name '*.C' -o -name '*.H' -o -path './Make/files' -o -path './Make/options' \) \
      -print | LC_ALL=C sort | while read -r f; do printf '%s\n' "$f"; cat "$f"; done) | sha256sum | cut -d' ' -f1
}
# the stamp: both trees, the library first (orchestrator/gas/profile.py: source_hash)
source_hash() {
  printf 'sandTurbulenceModels %s\nsandFoam %s\n' "$(tree_hash "$CLOSURES_SRC")" "$(tree_hash "$APP_SRC")" \
    | sha256sum | cut -d' ' -f1
}
WANT=$(source_hash)

up_to_date() {
  [ "${SANDSTORM_FORCE_BUILD:-0}" != 1 ] && [ -x "$BIN" ] && [ -f "$LIBRARY" ] \
    && [ "$(cat "$STAMP" 2>/dev/null)" = "$WANT" ]
}

if up_to_date; then
  exit 0
fi

mkdir -p "$CACHE" "$BIN_DIR" "$LIB_DIR"
# One build at a time (setup.sh may run from several shells at once); a second
# caller waits here and then finds the stamp up to date.
if command -v flock >/dev/null 2>&1; then
  exec 9> "$CACHE/build.lock"
  flock 9
  if up_to_date; then
    exit 0
  fi
fi
: > "$LOG"
START=$(date +%s)

fail() {
  say "building libsandTurbulenceModels and sandFoam failed: $*"
  say "last 30 lines of $LOG:"
  tail -n 30 "$LOG" | sed 's/^/    /'
  exit 1
}

log() { printf '==> %s\n' "$*" >> "$LOG"; }

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

# ---------------------------------------------------------------------------
# Debian: a source tree with wmake and the header trees of the installed version
# ---------------------------------------------------------------------------
debian_version() {
  dpkg-query -W -f='${Version}' libopenfoam 2>/dev/null || true
}
# version of the source package the installed binaries were built from (drops a binNMU "+bN")
debian_source_version() {
  dpkg-query -W -f='${source:Version}' libopenfoam 2>/dev/null || true
}

# Write a deb-src entry (deb822) mirroring the first Debian "deb" entry of the
# system sources, unless apt already knows a deb-src for the openfoam package.
ensure_deb_src() {
  local target=/etc/apt/sources.list.d/sandstorm-deb-src.sources
  if [ -f "$target" ]; then return 0; fi
  if grep -rqsE '^(Types:.*deb-src|deb-src )' /etc/apt/sources.list /etc/apt/sources.list.d/ 2>/dev/null; then
    return 0
  fi
  local src=/etc/apt/sources.list.d/debian.sources uris="" signed=""
  if [ -f "$src" ]; then
    # first stanza whose URIs point at a Debian archive that is not the security one
    uris=$(awk '/^URIs:/ && $2 !~ /security/ {print $2; exit}' "$src")
    signed=$(awk '/^Signed-By:/ {print $2; exit}' "$src")
  elif [ -f /etc/apt/sources.list ]; then
    uris=$(awk '$1 == "deb" && $0 !~ /security/ { for (i = 2; i <= NF; i++) if ($i ~ /^(https?|file|mirror)/) { print $i; exit } }' /etc/apt/sources.list)
  fi
  [ -n "$uris" ] || uris=http://deb.debian.org/debian
  [ -n "$signed" ] || signed=/usr/share/keyrings/debian-archive-keyring.gpg
  log "writing $target (URIs: $uris)"
  as_root tee "$target" >/dev/null <<EOF
# Added by sandstorm scripts/build-openfoam-app.sh: Debian's source of OpenFOAM
# (headers and wmake, which the binary packages do not ship).
Types: deb-src
URIs: $uris
Suites: bookworm
Components: main
Signed-By: $signed
EOF
  log "apt-get update"
  as_root apt-get update >> "$LOG" 2>&1 || fail "apt-get update"
}

prepare_debian_tree() {
  local version tree ready
  version=$(debian_version)
  [ -n "$version" ] || fail "the Debian package libopenfoam is not installed (run scripts/setup.sh)"
  ready="$SRC_CACHE/.ready-$version"
  if [ -f "$ready" ]; then
    TREE=$(cat "$ready")
    [ -x "$TREE/wmake/wmake" ] && return 0
  fi
  say "preparing OpenFOAM headers and wmake from Debian's source package (once; takes minutes)"
  mkdir -p "$SRC_CACHE/download"
  if ! ls "$SRC_CACHE"/download/openfoam_*.dsc >/dev/null 2>&1; then
    ensure_deb_src
    local srcversion
    srcversion=$(debian_source_version)
    log "apt-get source --download-only openfoam=$srcversion"
    (cd "$SRC_CACHE/download" && apt-get source --download-only "openfoam=$srcversion") >> "$LOG" 2>&1 \
      || (cd "$SRC_CACHE/download" && apt-get source --download-only openfoam) >> "$LOG" 2>&1 \
      || fail "apt-get source --download-only openfoam"
  fi
  local dsc
  dsc=$(ls "$SRC_CACHE"/download/openfoam_*.dsc | head -n1)
  tree="$SRC_CACHE/openfoam-$version"
  rm -rf "$tree" "$tree.tmp"
  if command -v dpkg-source >/dev/null 2>&1; then
    # unpacks the upstream tarball and applies Debian's patches (the ones the libraries were built with)
    log "dpkg-source -x $dsc"
    dpkg-source --no-check -x "$dsc" "$tree.tmp" >> "$LOG" 2>&1 || fail "dpkg-source -x $dsc"
  else
    local orig
    orig=$(ls "$SRC_CACHE"/download/openfoam_*.orig.tar.* | head -n1)
    mkdir -p "$tree.tmp"
    log "tar -xf $orig"
    tar -xf "$orig" -C "$tree.tmp" --strip-components=1 >> "$LOG" 2>&1 || fail "unpacking $orig"
    local deb
    deb=$(ls "$SRC_CACHE"/download/openfoam_*.debian.tar.* 2>/dev/null | head -n1 || true)
    if [ -n "$deb" ]; then
      tar -xf "$deb" -C "$tree.tmp" >> "$LOG" 2>&1 || fail "unpacking $deb"
      if [ -f "$tree.tmp/debian/patches/series" ]; then
        while read -r p _; do
          case "$p" in ''|'#'*) continue ;; esac
          (cd "$tree.tmp" && patch -p1 -N < "debian/patches/$p") >> "$LOG" 2>&1 || fail "applying debian/patches/$p"
        done < "$tree.tmp/debian/patches/series"
      fi
    fi
  fi
  mv "$tree.tmp" "$tree"
  TREE="$tree"

  # wmake itself (a few small C programs) and the lnInclude trees of the libraries we use.
  (
    set +eu
    source_openfoam "$TREE"
    cd "$TREE/wmake/src" && ./Allmake
  ) >> "$LOG" 2>&1 || fail "building wmake (wmake/src/Allmake)"
  (
    set +eu
    source_openfoam "$TREE"
    set -e
    for lib in OpenFOAM OSspecific/POSIX finiteVolume meshTools fvOptions sampling \
               TurbulenceModels/turbulenceModels TurbulenceModels/incompressible \
               transportModels transportModels/incompressible; do
      [ -d "$TREE/src/$lib" ] || { echo "missing src/$lib"; exit 1; }
      echo "wmakeLnInclude -u src/$lib"
      wmakeLnInclude -u "$TREE/src/$lib"
    done
  ) >> "$LOG" 2>&1 || fail "wmakeLnInclude"
  printf '%s\n' "$TREE" > "$ready"
}

# Source an OpenFOAM bashrc; it is not written for `set -eu` and may return non-zero.
source_openfoam() {
  local tree=$1
  set +eu
  # shellcheck disable=SC1091
  source "$tree/etc/bashrc" WM_MPLIB=SYSTEMOPENMPI >/dev/null 2>&1 || true
  export WM_PROJECT_DIR="$tree"
}

# ---------------------------------------------------------------------------
# Build: the library, then the application linked with it
# ---------------------------------------------------------------------------
mkdir -p "$CACHE/build"
BUILD_ROOT=$(mktemp -d "$CACHE/build/sandFoam.XXXXXX")
trap 'rm -rf "$BUILD_ROOT"' EXIT
for tree in "$CLOSURES_SRC" "$APP_SRC"; do
  dest="$BUILD_ROOT/$(basename "$tree")"
  mkdir -p "$dest"
  cp -R "$tree/." "$dest/"
  rm -rf "$dest"/Make/linux* "$dest"/lnInclude
done
BIN_TMP="$BUILD_ROOT/bin"
LIB_TMP="$BUILD_ROOT/lib"
mkdir -p "$BIN_TMP" "$LIB_TMP"

# wmake in both trees; the caller has set up the OpenFOAM environment
wmake_both() {
  export SANDSTORM_FOAM_BIN="$BIN_TMP"
  export SANDSTORM_FOAM_LIB="$LIB_TMP"
  command -v wmake
  (cd "$BUILD_ROOT/sandTurbulenceModels" && wmake -j "$JOBS" libso)
  [ -f "$LIB_TMP/libsandTurbulenceModels.so" ] || { echo "no $LIB_TMP/libsandTurbulenceModels.so"; exit 1; }
  (cd "$BUILD_ROOT/sandFoam" && wmake -j "$JOBS")
}

if [ -n "${WM_PROJECT_DIR:-}" ] && command -v wmake >/dev/null 2>&1 && [ -d "${WM_PROJECT_DIR}/src/OpenFOAM" ]; then
  MODE="the sourced OpenFOAM at $WM_PROJECT_DIR"
  say "building libsandTurbulenceModels and sandFoam against $MODE"
  ( set -e; wmake_both ) >> "$LOG" 2>&1 || fail "wmake"
else
  command -v dpkg-query >/dev/null 2>&1 || fail "no wmake on PATH and this is not a Debian system: source a full OpenFOAM v1912 first"
  prepare_debian_tree
  MODE="Debian's OpenFOAM $(debian_version) (/usr/lib)"
  say "building libsandTurbulenceModels and sandFoam against $MODE"
  (
    set +eu
    source_openfoam "$TREE"
    set -e
    # link against the installed Debian libraries
    export FOAM_LIBBIN=/usr/lib
    export FOAM_USER_LIBBIN="$LIB_TMP"
    wmake_both
  ) >> "$LOG" 2>&1 || fail "wmake"
fi

[ -f "$LIB_TMP/libsandTurbulenceModels.so" ] || fail "wmake finished but $LIB_TMP/libsandTurbulenceModels.so was not produced"
[ -x "$BIN_TMP/sandFoam" ] || fail "wmake finished but $BIN_TMP/sandFoam was not produced"
# the library first: a binary in place never lacks the library it was linked with
mv -f "$LIB_TMP/libsandTurbulenceModels.so" "$LIBRARY.new"
mv -f "$LIBRARY.new" "$LIBRARY"
mv -f "$BIN_TMP/sandFoam" "$BIN.new"
mv -f "$BIN.new" "$BIN"
printf '%s\n' "$WANT" > "$STAMP.new"
mv -f "$STAMP.new" "$STAMP"
say "built sandFoam in $(( $(date +%s) - START )) s -> $BIN (closures: $LIBRARY)"
