#!/usr/bin/env bash
# The README's picture of the nexting run: 5 simulated minutes of scenarios/nexting-ci.toml (the
# nexting experiment, thesis §5.3), then the pen from above at the last tick with the robot's
# path over those 5 minutes, coloured by the logged 2 s prediction of the forward light sensor,
# Light0@0.95 (blue low, red high; as thesis Fig. 6.6: it turns red before the lamp comes into
# view), and the chase view behind the robot. Deterministic: the same command draws the same pictures.
#
#   docs/nexting-snapshot.sh      # writes docs/nexting-top.png and docs/nexting-chase.png
set -euo pipefail
cd "$(dirname "$0")/.."
run=$(mktemp -d)
trap 'rm -rf "$run"' EXIT
cargo run --release --quiet -- run scenarios/nexting-ci.toml --ticks 3000 --out "$run/nexting" -q
cargo run --release --quiet -- render "$run/nexting" --at 3000 --view top --demon "Light0@0.95" \
  --width 640 --height 640 --out docs/nexting-top.png
cargo run --release --quiet -- render "$run/nexting" --at 3000 --view chase \
  --width 640 --height 480 --out docs/nexting-chase.png
