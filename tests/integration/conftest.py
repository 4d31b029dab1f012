"""Integration fixtures: real OS processes talking over Zenoh on loopback, scouting off."""


import pytest

from services.launch import free_port, spawn, stop
from shared import bus
from shared.config import Config


class Service:
    def __init__(self, argv: list[str]):
        self.proc = spawn(argv)
        self.output = ""

    def stop(self) -> str:
        self.output = stop(self.proc)
        return self.output


@pytest.fixture
def endpoint() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.fixture
def start_service():
    started: list[Service] = []

    def start(*argv: str) -> Service:
        s = Service(list(argv))
        started.append(s)
        return s

    yield start
    for s in started:
        s.stop()


@pytest.fixture
def session_to():
    opened = []

    def open_to(endpoint: str):
        cfg = Config()
        cfg.bus.mode, cfg.bus.listen, cfg.bus.connect = "peer", [], [endpoint]
        s = bus.open_session(cfg.bus)
        opened.append(s)
        return s

    yield open_to
    for s in opened:
        s.close()
