#!/usr/bin/env bash
# The SciPy peer, next to the Rust side of the same problems:
#   bash benches/peers/run.sh
# Creates benches/peers/.venv, installs SciPy from PyPI into it, runs scipy_peer.py, then the
# engine's criterion benchmark of the same problems (cargo bench --bench peer).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [ ! -x "$here/.venv/bin/python" ]; then
    python3 -m venv "$here/.venv"
    "$here/.venv/bin/pip" install --quiet "scipy==1.16.*"
fi
"$here/.venv/bin/python" "$here/scipy_peer.py"
cd "$here/../.."
cargo bench --bench peer
