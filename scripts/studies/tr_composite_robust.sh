#!/usr/bin/env bash
# tr_composite_robust: the TR-robot composite law tuned for the worst case over damping b on phi in [0, 50] N m s/rad and payload 1-3 kg, against the report's gains and the nominal tune's (spec: tr_composite_robust.yaml).
# usage: tr_composite_robust.sh [--out DIR] [--no-isolation] [study.sh options, e.g. --workers 2 --resume]
exec bash "$(dirname "${BASH_SOURCE[0]}")/run.sh" tr_composite_robust "$@"
