#!/usr/bin/env bash
# Regenerate the mission figures of README.md and docs/mission.md (about 17 minutes on the
# project's 2-core machine): the example mission (scenario 0) and `hut experiment mission` over
# the 50 held-out scenarios 1000-1049. Prints the tables the README and docs quote.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out}
hut mission --seed 0 --out "$out/mission_example" --no-progress
cp "$out/mission_example/map.png" docs/figures/mission_map.png
cp "$out/mission_example/gantt.png" docs/figures/mission_gantt.png
hut experiment mission --seeds 50 --out "$out/mission"
cp "$out/mission/mission.png" docs/figures/mission_experiment.png
