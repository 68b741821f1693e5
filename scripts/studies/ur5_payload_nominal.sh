#!/usr/bin/env bash
# ur5_payload_nominal: the UR5 picking up 2 kg at t = 5 s, direct adaptive control: KD, Lambda, Gamma tuned for RMS error and RMS effort at that one case (spec: ur5_payload_nominal.yaml).
# usage: ur5_payload_nominal.sh [--out DIR] [--no-isolation] [study.sh options, e.g. --workers 2 --resume]
exec bash "$(dirname "${BASH_SOURCE[0]}")/run.sh" ur5_payload_nominal "$@"
