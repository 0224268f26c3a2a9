#!/bin/bash
# The localization's accuracy in the twin over many seeds (issue 4's twin figures): flies a mission
# headless for each seed and prints one JSON object with, per run and aggregated, the run report's
# localization block. Not part of the test run.
#   tests/bench/localization_sweep.sh AGENT WORLD MISSION [SEEDS]
#   e.g. tests/bench/localization_sweep.sh build/agent/kestrel-agent boiler resources/missions/boiler_wall_sweep.yaml 20
set -euo pipefail
agent=$1 world=$2 mission=$3 seeds=${4:-20}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
field() { grep -m1 "\"$2\":" "$1" | sed 's/.*: *//; s/,$//'; }
echo "{\"world\": \"$world\", \"mission\": \"$mission\", \"runs\": ["
sep=""
for seed in $(seq 1 "$seeds"); do
  report=$work/$seed.json
  rc=0
  "$agent" --sim "$world" --headless --seed "$seed" --mission "$mission" --report "$report" \
    > "$work/$seed.log" 2>&1 || rc=$?
  if [ ! -s "$report" ]; then
    echo "localization_sweep: seed $seed: no report (exit $rc), see its log:" >&2
    tail -5 "$work/$seed.log" >&2
    continue
  fi
  printf '%s{"seed": %d, "exit": %d, "planar_rms_m": %s, "planar_max_m": %s, "yaw_rms_deg": %s, "yaw_max_deg": %s, "altitude_rms_m": %s, "altitude_max_m": %s, "ticks_lost": %s, "levels": %s, "collisions": %s}\n' \
    "$sep" "$seed" "$rc" "$(field "$report" planar_rms_m)" "$(field "$report" planar_max_m)" \
    "$(field "$report" yaw_rms_deg)" "$(field "$report" yaw_max_deg)" \
    "$(field "$report" altitude_rms_m)" "$(field "$report" altitude_max_m)" \
    "$(field "$report" ticks_lost)" "$(field "$report" levels)" \
    "$(grep -c '"what":' "$report" || true)"
  sep=","
done
echo "]}"
