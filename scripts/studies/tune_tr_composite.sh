#!/usr/bin/env bash
# tune_tr_composite: composite adaptive control (BGF) on the TR-robot circle, kd, Lambda, k1, lambda0, lambda_f tuned by Optuna TPE against the report's gains, then the best once through the ROS graph (spec: tune_tr_composite.yaml).
# usage: tune_tr_composite.sh [--out DIR] [--no-isolation] [study.sh options, e.g. --workers 2 --resume]
exec bash "$(dirname "${BASH_SOURCE[0]}")/run.sh" tune_tr_composite "$@"
