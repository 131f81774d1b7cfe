#!/bin/bash
# The rows of docs/validation/threshold.csv, from the worktree root after the runs:
#     bash cases/wind-tunnel/threshold/table.sh > docs/validation/threshold.csv
cd "$(dirname "$0")/../../.."
T=cases/wind-tunnel/threshold
args=(
"runs/threshold-0.4/reference/run:baseline (cloud.toml at u* = 0.4):sandstorm study $T/knobs-0.4.toml --out runs/threshold-0.4  # point reference"
"runs/threshold-0.4/turbulence-mixing-length_solid-fraction/run:mixing length solid-fraction:same study; point turbulence-mixing-length_solid-fraction"
"runs/threshold-0.4/stiffness_factor-10.0/run:modulus 5e8 Pa (dem_dt 6.3e-7 s):same study; point stiffness_factor-10.0"
"runs/threshold-e0.6:restitution 0.6:sandstorm run $T/restitution-0.6.toml --out runs/threshold-e0.6"
"runs/threshold-tall:box 0.3 m tall:sandstorm run $T/tall-0.3m.toml --out runs/threshold-tall"
"runs/threshold-launched-lift-0.4:launched 30 grains (bed lifted 0.33 mm):sandstorm run $T/launched-lift-0.4.toml --out runs/threshold-launched-lift-0.4"
"runs/threshold-launched30-0.4:launched 30 grains (bed as at rest):sandstorm run $T/launched30-0.4.toml --out runs/threshold-launched30-0.4"
)
for r in runs/threshold-dt4e-5 runs/threshold-length-0.1 runs/threshold-launched5-0.4 runs/threshold-launched5-0.5 runs/threshold-u0.45; do
  [ -f $r/transport.csv ] || continue
  case $r in
    *launched5-0.4) args+=("$r:launched 5 grains:sandstorm run $T/launched5-0.4.toml --out $r");;
    *launched5-0.5) args+=("$r:launched 5 grains:sandstorm run $T/launched5-0.5.toml --out $r");;
    *launched5-0.3) args+=("$r:launched 5 grains:sandstorm run $T/launched5-0.3.toml --out $r");;
    *u0.45) args+=("$r:baseline at u* = 0.45:sandstorm run $T/baseline-0.45.toml --out $r");;
    *length-0.1) args+=("$r:box 0.1 m long (2000 grains):sandstorm run $T/length-0.1m.toml --out $r");;
    *dt4e-5) args+=("$r:fluid step 4e-5 s (25 DEM steps):sandstorm run $T/fluid-dt-4e-5.toml --out $r");;
  esac
done
# a row for a study point's run, when it ran: point RUN_DIR VARIANT COMMAND
point() { [ -f "$1/transport.csv" ] && args+=("$1:$2:$3") || true; }
S=runs/threshold-seeds-0.4
point $S/reference/run "box 0.1 m long, seed 2009 (third run)" "sandstorm study $T/seeds-0.4.toml --out $S  # point reference"
point $S/seed-2010/run "box 0.1 m long, seed 2010" "same study; point seed-2010"
point $S/seed-2011/run "box 0.1 m long, seed 2011" "same study; point seed-2011"
S=runs/threshold-length-sweep
point $S/reference/run "box 0.1 m long at u* = 0.45" "sandstorm study $T/length-0.1m-sweep.toml --out $S  # point reference; continued to 3.5 s (see section 8)"
point $S/friction_velocity_m_s-0.5/run "box 0.1 m long at u* = 0.5" "same study; point friction_velocity_m_s-0.5; continued to 3.5 s"
S=runs/threshold-seeds-0.45
point $S/reference/run "box 0.1 m long at u* = 0.45, seed 2010" "sandstorm study $T/seeds-0.45.toml --out $S  # point reference"
point $S/seed-2011/run "box 0.1 m long at u* = 0.45, seed 2011" "same study; point seed-2011"
.venv/bin/python $T/table.py "${args[@]}"
