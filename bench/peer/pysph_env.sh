# Sourced by the PySPH peer scripts: the virtual environment with PySPH 1.0b2 and the versions it
# builds with, installed into target/peer-venv (not the system) the first time (~5 min; needs
# python3 with headers, a C compiler and the PyPI index). Sets $venv.
venv=${PEER_VENV:-target/peer-venv}  # PEER_VENV: an existing venv with pysph 1.0b2
if [ ! -x "$venv/bin/pysph" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q "numpy==1.26.4" "cython==3.0.12" "setuptools==65.5.0" wheel==0.48.0 \
        "mako==1.4.3" "cyarray==1.2" "compyle==0.9.1" "pytools==2026.1.1" "beaker==1.14.1"
    "$venv/bin/pip" install -q --no-build-isolation "pysph==1.0b2"
fi
