#!/usr/bin/env bash
# ur5_payload_robust: the UR5 picking up 0-5 kg at t = 5 s, direct adaptive control: KD, Lambda, Gamma tuned for the worst RMS error and RMS effort over six payloads (spec: ur5_payload_robust.yaml).
# usage: ur5_payload_robust.sh [--out DIR] [--no-isolation] [study.sh options, e.g. --workers 2 --resume]
exec bash "$(dirname "${BASH_SOURCE[0]}")/run.sh" ur5_payload_robust "$@"
