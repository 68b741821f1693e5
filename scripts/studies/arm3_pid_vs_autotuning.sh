#!/usr/bin/env bash
# arm3_pid_vs_autotuning: 3-DOF arm on Choi's six-line path (9 s, three laps): a fixed inverse-optimal PID (spec: arm3_pid_vs_autotuning.yaml)
# usage: arm3_pid_vs_autotuning.sh [--out DIR] [--no-isolation] [study.sh options, e.g. --workers 2 --resume]
exec bash "$(dirname "${BASH_SOURCE[0]}")/run.sh" arm3_pid_vs_autotuning "$@"
