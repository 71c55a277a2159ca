#!/usr/bin/env bash
# Regenerate the mode-experiment figures of README.md and docs/mission.md (about 17 minutes on
# the project's 2-core machine): `hut experiment modes` with the paper's 15 participants as 15
# simulated operators, 6 scenarios each, every scenario flown in the three modes (scenario
# seeds 4000-4089, held out: the operator models were shaped on 2000-2005 and 3000-3044).
# Prints the table the README and docs quote.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out}
hut experiment modes --operators 15 --episodes 6 --out "$out/modes"
cp "$out/modes/modes.png" docs/figures/modes.png
cp "$out/modes/modes_tracks.png" docs/figures/modes_tracks.png
