from pathlib import Path

import pytest

from codesign.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"


@pytest.fixture(scope="session")
def reference():
    return load_problem(PROBLEMS / "reference.yaml")
