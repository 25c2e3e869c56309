# Sourced by the other scripts: points the build at the project-local libtorch (PyPI torch wheel).
BKIND3D_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BKIND3D_SITE=$(ls -d "$BKIND3D_ROOT"/.venv/lib/python3*/site-packages 2>/dev/null | head -n 1)
export LIBTORCH="${BKIND3D_SITE:-$BKIND3D_ROOT/.venv/lib/python3.11/site-packages}/torch"
export LD_LIBRARY_PATH="$LIBTORCH/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
