#!/usr/bin/env bash
# README command 1: set up, build, render the built-in Cornell box and run ssdo on it.
# Writes demo/aovs.exr (the renderer-style AOVs), demo/ssdo.exr (with the SSDO layers)
# and demo/ssdo.png (a preview of SSDO_beauty) plus demo/ssao.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
mkdir -p demo
SSDO=build/cli/ssdo
$SSDO scene cornell --size 640x480 -o demo/aovs.exr --mesh demo/cornell.obj
$SSDO demo/aovs.exr -o demo/ssdo.exr --env-color 0.6,0.7,0.9 --beauty-direct --preview demo/ssdo.png
$SSDO demo/aovs.exr -o demo/ssao.exr --effects ao --preview demo/ssao.png -q
echo "demo: wrote demo/ssdo.exr, demo/ssdo.png (SSDO_beauty) and demo/ssao.png (SSAO)"
