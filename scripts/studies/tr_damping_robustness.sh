#!/usr/bin/env bash
# tr_damping_robustness: Direct, indirect and composite adaptive control of the TR-robot (report gains) on the circle (spec: tr_damping_robustness.yaml)
# usage: tr_damping_robustness.sh [--out DIR] [--no-isolation] [study.sh options, e.g. --workers 2 --resume]
exec bash "$(dirname "${BASH_SOURCE[0]}")/run.sh" tr_damping_robustness "$@"
