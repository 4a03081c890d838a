#!/usr/bin/env bash
# capture.sh BIN OUT [REPO]: run every bundled scene and command with the binary BIN from
# the checkout REPO (default: this one), saving stdout, stderr, exit code and every
# file written under OUT. Before a refactor, capture with the old binary; after it, with
# the new one; then `compare.sh OLD NEW`. Takes about 3 minutes on 2 cores.
set -u
BIN=$(realpath "$1"); OUT=$(realpath -m "$2")
rm -rf "$OUT"; mkdir -p "$OUT"
cd "${3:-$(dirname "$0")/../..}"
export CI=1
rec() { # name, then command; saves stdout, stderr, exit code
  local name=$1; shift
  "$@" > "$OUT/$name.stdout" 2> "$OUT/$name.stderr"; echo $? > "$OUT/$name.rc"
}
for s in scenes/*.toml scenes/regression/*.toml; do
  n=$(echo "$s" | tr / _)
  rec "run-json-$n" "$BIN" run "$s" --json
  rec "run-text-$n" "$BIN" run "$s"
  rec "run-out-$n" "$BIN" run "$s" --out "$OUT/out-$n"
done
rec check "$BIN" check scenes/regression
rec check-all "$BIN" check scenes/regression scenes/prototype-turn-half-pi.toml
rec rrd "$BIN" run scenes/prototype-fold-turn-unfold.toml --rrd "$OUT/fold.rrd" --patch-forces
rec rrd2 "$BIN" run scenes/regression/narrow-corridor-collides.toml --rrd "$OUT/narrow.rrd"
rec rrd3 "$BIN" run scenes/regression/route-rail-ilab.toml --rrd "$OUT/rail.rrd"
rec rrd4 "$BIN" run scenes/regression/route-office.toml --rrd "$OUT/office.rrd"
rec safety "$BIN" safety --b1 0.75 --alpha 2pi/3 --beta 0.5pi
rec safety-json "$BIN" safety --b1 0.45 --alpha pi/3 --beta 0.75pi --json
rec validate "$BIN" validate --widths 0.3,0.5,0.7 --alphas pi/3,pi/2 --betas 0.3pi:0.9pi:0.2pi --csv "$OUT/validate.csv"
rec validate-lumped "$BIN" validate --ground lumped --widths 0.4,0.6 --alphas pi/2 --betas 0.5pi,0.7pi
rec calibrate "$BIN" calibrate --betas 0.3pi:0.9pi:0.2pi --out "$OUT/calib.toml"
rec optimize-one "$BIN" optimize --b1 0.5 --alpha pi/2 --json --write-scene "$OUT/opt-scene.toml"
rec optimize-one-text "$BIN" optimize --b1 0.6 --b2 0.5 --alpha pi/3 --v-t 0.5:1.5:0.5
rec optimize-lumped "$BIN" optimize --b1 0.5 --alpha 2pi/3 --ground lumped --robot paper-sim --json
rec compare "$BIN" compare --b1 0.6 --alpha pi/2
rec compare-json "$BIN" compare --b1 0.5 --alpha pi/3 --json
rec drive "$BIN" drive scenes/regression/drive-three-corners.toml --quick --json
rec drive-imp "$BIN" drive scenes/drive-impossible-corner.toml --quick
rec route-office "$BIN" route scenes/maps/office.toml --start 2.4,1.0,pi/2 --goal 17.65,9.0 --out "$OUT/route-office.toml" --png "$OUT/route-office.png"
rec route-rubble "$BIN" route scenes/maps/rubble.toml --start 1.3,1.25,0 --goal 2.0,6.35 --out "$OUT/route-rubble.toml" --quick
rec route-blocked "$BIN" route scenes/maps/no-route.toml --start 1.5,1.5,0 --goal 6.0,3.0 --out "$OUT/route-blocked.toml"
rec reach-rubble "$BIN" reach scenes/maps/rubble.toml --start 1.3,1.25,0 --png "$OUT/reach-rubble.png"
for w in fig7 fig8 fig9 fig10; do
  rec "sweep-$w" "$BIN" sweep scenes/sweeps/$w.toml --out "$OUT/sweep-$w.csv" --quiet
done
rec sweep-shard0 "$BIN" sweep scenes/sweeps/fig7.toml --shard 0/2 --out "$OUT/s0.csv" --quiet
rec sweep-shard1 "$BIN" sweep scenes/sweeps/fig7.toml --shard 1/2 --out "$OUT/s1.csv" --quiet
rec merge "$BIN" merge scenes/sweeps/fig7.toml "$OUT/s0.csv" "$OUT/s1.csv" --out "$OUT/merged.csv"
rec plot "$BIN" plot "$OUT/sweep-fig7.csv" --x control.beta --y turn.radius_m --group ground.model --x-in-pi --out "$OUT/plot.svg"
rec accuracy "$BIN" accuracy --dts-ms 1,2 --substeps 1,2
rec optimize-table "$BIN" optimize --table --out "$OUT/table2"
rec reproduce "$BIN" reproduce --out "$OUT/reproduce"
rec help "$BIN" --help
for c in run check safety validate calibrate optimize compare drive route reach sweep merge plot reproduce accuracy; do rec "help-$c" "$BIN" $c --help; done
echo captured
