#!/usr/bin/env bash
# run.sh NAME [--out DIR] [--no-isolation] [study.sh options...]: the study scripts/studies/NAME.yaml
# on the embedded cluster into DIR (default results/studies/NAME). By default inside a
# loopback-only network namespace of its own (scripts/ns.sh: the Dask servers and the
# confirmation's ROS graph reach nothing outside, no process outlives the run).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
name="$1"; shift
out="$root/results/studies/$name"; isolate=1; pass=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --no-isolation) isolate=0; pass+=("$1"); shift ;;
    *) pass+=("$1"); shift ;;
  esac
done
command=(bash "$root/scripts/study.sh" "$here/$name.yaml" --out "$out" "${pass[@]+"${pass[@]}"}")
if [ "$isolate" = 1 ]; then
  "$root/scripts/ns.sh" "${command[@]}"
else
  "${command[@]}"
fi
