"""Fixtures of the robot's integration tests: a loopback endpoint and sessions to it."""

import pytest

from services.launch import connect, loopback_endpoint


@pytest.fixture
def endpoint() -> str:
    return loopback_endpoint()


@pytest.fixture
def session_to():
    opened = []

    def open_to(ep: str):
        opened.append(connect(ep))
        return opened[-1]

    yield open_to
    for s in opened:
        s.close()
