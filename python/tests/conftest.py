"""Shared fixtures: the repository's scenarios and a small test scenario."""

from pathlib import Path

import pytest

import uavmilp

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent


@pytest.fixture(scope="session")
def tiny_path() -> Path:
    return HERE / "data" / "tiny.toml"


@pytest.fixture(scope="session")
def tiny(tiny_path) -> "uavmilp.Scenario":
    return uavmilp.Scenario.from_toml(tiny_path)


@pytest.fixture(scope="session")
def tiny_report(tiny) -> "uavmilp.Report":
    return uavmilp.plan(tiny)


@pytest.fixture(scope="session")
def scenarios_dir() -> Path:
    return REPO / "scenarios"
