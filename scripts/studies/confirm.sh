#!/usr/bin/env bash
# confirm.sh [--out DIR] [--no-isolation] PLANT.yaml TRAJECTORY.yaml CONTROLLER.yaml DURATION:
# one case "best" of the experiments' lib.sh (recorder, trajectory, controller and plant nodes
# with these parameter files, lockstep, DURATION sim seconds) into DIR/best/bag. A tune's
# confirmation run (adaptive_control_ros.studies.confirm writes the files and reads the bag).
args=() files=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) args+=("$1" "$2"); shift 2 ;;
    --no-isolation) args+=("$1"); shift ;;
    *) files+=("$1"); shift ;;
  esac
done
if [ "${#files[@]}" -ne 4 ]; then
  echo "usage: $0 [--out DIR] [--no-isolation] PLANT.yaml TRAJECTORY.yaml CONTROLLER.yaml DURATION" >&2
  exit 2
fi
# the cases run in their own folder: the files as absolute paths, so that relative ones work
for i in 0 1 2; do
  [ -f "${files[$i]}" ] || { echo "$0: no such file ${files[$i]}" >&2; exit 2; }
  files[$i]="$(realpath "${files[$i]}")"
done
source "$(dirname "${BASH_SOURCE[0]}")/../experiments/lib.sh"
experiment_init study_confirmation "${args[@]+"${args[@]}"}"
OBSERVER=()
PLANT=(--params-file "${files[0]}")
TRAJECTORY=(--params-file "${files[1]}")
CONTROLLER=(--params-file "${files[2]}")
run_case best "${files[3]}"
