#!/usr/bin/env bash
# study.sh SPEC.yaml [--out DIR] [--workers N | --scheduler ADDRESS] [--trials N] [--resume]
#          [--tls-ca-file F --tls-cert F --tls-key F] [--dashboard 127.0.0.1:PORT] [--no-confirm]
# A tune or a sweep from one spec (adaptive_control_ros.studies), each trial an in-process run
# on a Dask worker; outputs in DIR (default results/studies/NAME). `--help` for the options.
# The embedded cluster listens on 127.0.0.1 only. A Dask scheduler runs any code a client sends
# it: never leave a scheduler port open to a network you do not control (use TLS).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh" >/dev/null
# shellcheck disable=SC1091
source "$root/scripts/env.sh"
exec python -m adaptive_control_ros.studies "$@"
