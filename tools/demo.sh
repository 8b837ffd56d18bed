#!/bin/sh
# make demo: until the flight pipeline exists, runs the executive's example schedule.
set -e
BUILD=${1:-build}
"$BUILD"/kestrel run executive/examples/counter_30hz_500hz.yaml --out runs/demo
