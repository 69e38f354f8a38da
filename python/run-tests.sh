#!/usr/bin/env bash
# Builds the tcpcal Python package in a fresh virtual environment (under python/target/)
# and runs its pytest suite. Fails loudly: any failing step stops the script non-zero.
# Usage: python/run-tests.sh [pytest arguments]   (PYTHON=python3.11 to choose the interpreter)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
python="${PYTHON:-python3}"
venv="$here/target/venv"
echo "python/run-tests.sh: $("$python" --version) → $venv"
rm -rf "$venv"
"$python" -m venv "$venv"
# shellcheck disable=SC1091
source "$venv/bin/activate"
python -m pip install --quiet --upgrade pip
python -m pip install --quiet maturin numpy pytest
# The venv's maturin builds the extension (release, this crate's committed Cargo.lock).
build_log="$here/target/pip-install.log"
if ! python -m pip install --no-build-isolation --verbose "$here" >"$build_log" 2>&1; then
    tail -n 60 "$build_log"
    echo "python/run-tests.sh: FAILED: pip install ./python (full log: $build_log)" >&2
    exit 1
fi
grep -E 'Finished|Successfully installed' "$build_log" || true
# The CLI from the same sources, lock and profile (the tests compare with it); it reuses
# the library the extension build compiled.
(cd "$here" && cargo build --release --locked --quiet -p tcpcal --bin tcpcal)
export TCPCAL_CLI="$here/target/release/tcpcal"
python -c 'import tcpcal; print("tcpcal", tcpcal.__version__, "from", tcpcal.__file__)'
cd "$here"
# The venv's pytest (not `python -m pytest`, which would put python/ on sys.path and
# import the source tree's tcpcal/ without its native module): tests import the installed
# package.
"$venv/bin/pytest" -p no:cacheprovider tests "$@"
