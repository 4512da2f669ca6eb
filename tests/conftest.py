"""Shared fixtures: the tiny hand-made instances of :mod:`tests.tiny` and the bundled ones."""

from __future__ import annotations

import pytest

import instances
from instances import Instance

from .tiny import TINY, instance_doc


@pytest.fixture(params=sorted(TINY))
def tiny_name(request: pytest.FixtureRequest) -> str:
    """Each tiny instance's name in turn."""
    return str(request.param)


@pytest.fixture
def tiny(tiny_name: str) -> Instance:
    """Each tiny instance in turn, parsed."""
    return instances.parse(instance_doc(tiny_name))


@pytest.fixture(scope="session")
def sf_micro() -> Instance:
    return instances.load("sf-micro")


@pytest.fixture(scope="session")
def sf_small() -> Instance:
    return instances.load("sf-small")


@pytest.fixture(scope="session")
def sf_large() -> Instance:
    return instances.load("sf-large")
