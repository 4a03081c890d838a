#!/usr/bin/env bash
# The peer benchmark: a venv with MuJoCo from PyPI (pinned), then compare.py.
#   bash benches/peer/run.sh [compare.py options]
# Needs target/release/ameoba (cargo build --release) unless --ameoba says where it is.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${AMEOBA_PEER_VENV:-$here/.venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet "mujoco==4.0.1"
fi
cd "$here"
exec "$venv/bin/python" compare.py "$@"
