import pytest

from shared.config import Config


@pytest.fixture
def config() -> Config:
    return Config()
