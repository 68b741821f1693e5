#!/usr/bin/env bash
# tr_damping_robustness: direct, indirect and composite on the TR-robot circle over unmodelled damping b in [0, 200] (9 values) x payload mass 1, 2, 3 kg: where the late error passes 1 mm (spec: tr_damping_robustness.yaml).
# usage: tr_damping_robustness.sh [--out DIR] [--no-isolation] [study.sh options, e.g. --workers 2 --resume]
exec bash "$(dirname "${BASH_SOURCE[0]}")/run.sh" tr_damping_robustness "$@"
