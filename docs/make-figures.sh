#!/usr/bin/env bash
# Regenerate the committed figures under docs/ (shown in the README) with `batting plot`.
# Usage: docs/make-figures.sh   (from anywhere; builds the release binary first)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p batting-cli
bin="${CARGO_TARGET_DIR:-target}/release/batting"
"$bin" plot fig5 --scenario paper-ellipse --out docs/fig5.png
"$bin" plot fig6 --scenario paper-ellipse --out docs/fig6.png
"$bin" plot fig7 --scenario paper-ellipse --out docs/fig7.png
"$bin" plot fig7 --scenario paper-polygon --out docs/fig7-polygon.png
