#!/usr/bin/env bash
# The main job: set up if needed, then crawl the default scenario (horizontal paper, 0.5 Hz),
# print its numbers as JSON and render its video to out/crawl/.
# Optional arguments: scenario name and gait frequency in Hz, e.g. scripts/run.sh vertical-acrylic 0.5
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/bootstrap.sh"
cd "$root"
scenario="${1:-horizontal-paper}"
frequency="${2:-0.5}"
mkdir -p out/crawl
"$root/.venv/bin/bistable-robot" crawl --scenario "$scenario" --frequency "$frequency" --cycles 4 --json \
    | tee "out/crawl/$scenario.json"
"$root/.venv/bin/bistable-robot" render --scenario "$scenario" --frequency "$frequency" --seconds 8 \
    -o "out/crawl/$scenario.mp4"
