"""Shared helpers of the Python tests: repository paths and reference data."""
import json
import pathlib

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
MODELS = ROOT / "models"


def load_json(path):
    """Reference JSON with the "NaN"/"Infinity" strings of the riccati set as floats."""

    def fix(v):
        if isinstance(v, str) and v in ("NaN", "Infinity", "-Infinity"):
            return float(v.replace("Infinity", "inf"))
        if isinstance(v, list):
            return [fix(x) for x in v]
        if isinstance(v, dict):
            return {k: fix(x) for k, x in v.items()}
        return v

    return fix(json.loads(pathlib.Path(path).read_text()))


def rel(a, b):
    """Relative Frobenius distance of a to the reference b."""
    a, b = np.asarray(a), np.asarray(b)
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300)


def sorted_eigs(v):
    v = np.asarray(v, dtype=complex)
    return v[np.lexsort((v.imag, v.real))]


def same_eigs(a, b, rtol):
    """Same multiset of eigenvalues within rtol (greedy nearest matching)."""
    a, b = list(np.asarray(a, complex)), list(np.asarray(b, complex))
    if len(a) != len(b):
        return False
    scale = max(max(abs(x) for x in b), 1e-300) if b else 1.0
    for x in a:
        j = min(range(len(b)), key=lambda k: abs(b[k] - x))
        if abs(b[j] - x) > rtol * scale:
            return False
        b.pop(j)
    return True


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(20261217)
