#!/usr/bin/env bash
# Creates the peers' own virtual environments for bench/falsify.py (they conflict with each other
# and with cegis's environment, so they never go into it): bench/.venvs/verifai, bench/.venvs/staliro.
# Usage: bash bench/peers/setup.sh   (about 2 minutes; needs the package index)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
venvs="$here/.venvs"
python="${PYTHON:-python3.11}"
mkdir -p "$venvs"
echo "*" > "$venvs/.gitignore"  # keep the environments out of git

make_venv() {  # name, then the pip requirements
    local name="$1"
    shift
    if [ ! -x "$venvs/$name/bin/python" ]; then
        "$python" -m venv "$venvs/$name"
    fi
    "$venvs/$name/bin/python" -m pip install --quiet --disable-pip-version-check "$@"
}

# VerifAI's Bayesian-optimisation sampler needs its bayesopt extra (GPy/GPyOpt).
make_venv verifai "verifai[bayesopt]==2.2.0" || make_venv verifai "verifai==2.2.0"
make_venv staliro "psy-taliro==3.2.0"
echo "peer environments ready in $venvs"
