#!/usr/bin/env bash
# arm3_pid_vs_autotuning: 3-DOF arm on Choi's six-line path, a fixed PID tuned by Optuna for the worst of three forearm payloads against Choi's auto-tuning PID and the nominal tune's PID (spec: arm3_pid_vs_autotuning.yaml).
# usage: arm3_pid_vs_autotuning.sh [--out DIR] [--no-isolation] [study.sh options, e.g. --workers 2 --resume]
exec bash "$(dirname "${BASH_SOURCE[0]}")/run.sh" arm3_pid_vs_autotuning "$@"
