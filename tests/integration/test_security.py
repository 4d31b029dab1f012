"""Zenoh's own access control, passwords and TLS (shared/security.py, docs/SECURITY.md).

A real router process (`semaforr router --security FILE`) with access control on, and client
sessions in this process, over loopback with explicit endpoints and multicast scouting off. The
security file is docs/security.example.yaml itself, copied next to certificates and passwords
made here, so the example is known to work.
"""

import datetime
import ipaddress
import json
import shutil
import stat
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import pytest
import yaml
import zenoh

from services.launch import child_env, free_port, spawn, stop
from shared import bus, keys
from shared.config import BusConfig
from shared.security import SecurityError, access_control, apply_client, load_security

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "security.example.yaml"
NAMES = ("simulator", "explorer", "planner", "advisors", "arbiter", "recorder")
WAIT_S = 0.3  # how long a put that should not arrive is given to arrive anyway


# -- a certificate authority, certificates and passwords in tmp --------------------------------

def make_certificates(where: Path, names: list[str], ca_name: str = "semaforr test CA") -> None:
    """`ca.pem`, and `<name>.pem` / `<name>.key` signed by it (CN = name, valid for 127.0.0.1)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

    where.mkdir(parents=True, exist_ok=True)
    now = datetime.datetime.now(datetime.timezone.utc)
    valid = dict(not_valid_before=now - datetime.timedelta(minutes=5), not_valid_after=now + datetime.timedelta(days=1))

    def builder(subject: str, issuer: str, public_key):
        b = x509.CertificateBuilder().subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, subject)]))
        b = b.issuer_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, issuer)])).public_key(public_key)
        return (b.serial_number(x509.random_serial_number()).not_valid_before(valid["not_valid_before"])
                .not_valid_after(valid["not_valid_after"]))

    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca = (builder(ca_name, ca_name, ca_key.public_key())
          .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
          .add_extension(x509.KeyUsage(digital_signature=True, content_commitment=False, key_encipherment=False,
                                       data_encipherment=False, key_agreement=False, key_cert_sign=True,
                                       crl_sign=True, encipher_only=False, decipher_only=False), critical=True)
          .add_extension(x509.SubjectKeyIdentifier.from_public_key(ca_key.public_key()), critical=False)
          .sign(ca_key, hashes.SHA256()))
    (where / "ca.pem").write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    for name in names:
        key = ec.generate_private_key(ec.SECP256R1())
        cert = (builder(name, ca_name, key.public_key())
                .add_extension(x509.SubjectAlternativeName([x509.DNSName("localhost"),
                                                            x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]),
                               critical=False)
                .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
                .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH,
                                                      ExtendedKeyUsageOID.CLIENT_AUTH]), critical=False)
                .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()),
                               critical=False)
                .sign(ca_key, hashes.SHA256()))
        (where / f"{name}.pem").write_bytes(cert.public_bytes(serialization.Encoding.PEM))
        (where / f"{name}.key").write_bytes(key.private_bytes(serialization.Encoding.PEM,
                                                              serialization.PrivateFormat.PKCS8,
                                                              serialization.NoEncryption()))


def write_passwords(where: Path) -> None:
    (where / "passwords").mkdir(parents=True, exist_ok=True)
    for name in NAMES:
        if name == "arbiter":  # the example takes the arbiter's from the environment
            continue
        (where / "passwords" / name).write_text(f"secret-of-{name}\n")


def without_tls(example: Path, out: Path) -> Path:
    """The example with its TLS parts taken out: users and access control over plain TCP."""
    data = yaml.safe_load(example.read_text())
    data.pop("tls")
    data["router"].pop("tls")
    for entry in data["services"].values():
        entry.pop("tls")
        entry.pop("cert_common_name")
    out.write_text(yaml.safe_dump(data))
    return out


def write_router_config(security: Path, endpoint: str) -> subprocess.CompletedProcess:
    """What the docs say to run: the router's JSON5 and the user:password dictionary."""
    return subprocess.run([sys.executable, "-m", "shared.security", "router-config", str(security),
                           "--listen", endpoint, "--out", str(security.parent / "router.json5"),
                           "--dictionary-out", str(security.parent / "users.txt")],
                          env=child_env(), capture_output=True, text=True, timeout=30)


class Bus:
    """A running router with access control on, and sessions opened as any service."""

    def __init__(self, security: Path, endpoint: str):
        self.security, self.endpoint = security, endpoint
        self.run = ""
        self.sessions: list[zenoh.Session] = []
        done = write_router_config(security, endpoint)
        assert done.returncode == 0, done.stderr
        self.router = spawn(["router", "--listen", endpoint, "--security", str(security)])

    def key(self, name: str) -> str:
        return bus.Keys(self.run).key(name)

    def bus_config(self, service: str, **changes) -> BusConfig:
        cfg = BusConfig(mode="client", listen=[], connect=[self.endpoint], security=str(self.security),
                        service=service, connect_timeout_s=10.0)
        for k, v in changes.items():
            setattr(cfg, k, v)
        return cfg

    def open(self, service: str, **changes) -> zenoh.Session:
        s = bus.open_session(self.bus_config(service, **changes))
        self.sessions.append(s)
        return s

    def open_raw(self, cfg: zenoh.Config) -> zenoh.Session:
        s = zenoh.open(cfg)
        self.sessions.append(s)
        return s

    def for_one_test(self):
        """A run id of its own, and its sessions closed after it."""
        self.run = f"sec-{uuid.uuid4().hex[:6]}"
        yield self
        self.close_sessions()

    def close_sessions(self) -> None:
        while self.sessions:
            self.sessions.pop().close()

    def close(self) -> str:
        self.close_sessions()
        return stop(self.router)


def running_router(security: Path, endpoint: str):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SEMAFORR_ARBITER_PASSWORD", "secret-of-arbiter")  # the example's password_env
        b = Bus(security, endpoint)
        yield b
        print(b.close())


@pytest.fixture(scope="module")
def tcp_router(tmp_path_factory):
    """The example minus TLS: passwords and access control over tcp/127.0.0.1."""
    where = tmp_path_factory.mktemp("security-tcp")
    write_passwords(where)
    yield from running_router(without_tls(EXAMPLE, where / "security.yaml"), f"tcp/127.0.0.1:{free_port()}")


@pytest.fixture
def tcp_bus(tcp_router):
    yield from tcp_router.for_one_test()


def _tls_compiled_in(where: Path) -> str:
    """'' if this eclipse-zenoh wheel can listen on TLS, else why not."""
    cfg = zenoh.Config.from_json5(json.dumps({
        "mode": "peer", "listen": {"endpoints": [f"tls/127.0.0.1:{free_port()}"]},
        "scouting": {"multicast": {"enabled": False}},
        "transport": {"link": {"tls": {"listen_certificate": str(where / "tls" / "router.pem"),
                                       "listen_private_key": str(where / "tls" / "router.key")}}}}))
    try:
        zenoh.open(cfg).close()
    except zenoh.ZError as exc:
        return str(exc)
    return ""


@pytest.fixture(scope="module")
def tls_router(tmp_path_factory):
    """The example itself: passwords, mTLS (the certificate's CN is checked too) and access
    control over tls/127.0.0.1."""
    where = tmp_path_factory.mktemp("security-tls")
    make_certificates(where / "tls", ["router", *NAMES])
    write_passwords(where)
    why = _tls_compiled_in(where)
    if why:
        pytest.skip(f"TLS is not compiled into this eclipse-zenoh wheel: {why}")
    shutil.copy(EXAMPLE, where / "security.yaml")
    yield from running_router(where / "security.yaml", f"tls/127.0.0.1:{free_port()}")


@pytest.fixture
def tls_bus(tls_router):
    yield from tls_router.for_one_test()


# -- what arrives -------------------------------------------------------------------------------

class Inbox:
    def __init__(self):
        self.items: list[tuple[str, bytes]] = []
        self.cond = threading.Condition()

    def __call__(self, sample: zenoh.Sample) -> None:
        with self.cond:
            self.items.append((str(sample.key_expr), bytes(sample.payload.to_bytes())))
            self.cond.notify_all()

    def wait_for(self, payload: bytes, timeout_s: float = 3.0) -> bool:
        with self.cond:
            return self.cond.wait_for(lambda: any(p == payload for _, p in self.items), timeout_s)

    def payloads(self) -> list[bytes]:
        with self.cond:
            return [p for _, p in self.items]


def put_until_seen(session: zenoh.Session, key: str, inbox: Inbox, tag: bytes, timeout_s: float = 3.0) -> None:
    """Put until a subscriber sees it: declarations take a moment to reach the router."""
    deadline = time.monotonic() + timeout_s
    n = 0
    while time.monotonic() < deadline:
        n += 1
        session.put(key, tag + b"-%d" % n)
        if inbox.wait_for(tag + b"-%d" % n, 0.1):
            return
    raise AssertionError(f"{tag!r} on {key} never arrived")


def watched_by_the_planner(b: Bus) -> Inbox:
    inbox = Inbox()
    inbox.subscriber = b.open("planner").declare_subscriber(f"{bus.PREFIX}/{b.run}/**", inbox)
    return inbox


def only_the_owners_are_delivered(b: Bus) -> None:
    inbox = watched_by_the_planner(b)
    arbiter, simulator, advisors = b.open("arbiter"), b.open("simulator"), b.open("advisors")
    put_until_seen(arbiter, b.key("arbiter_decision"), inbox, b"arbiter-decision")
    put_until_seen(simulator, b.key("sim_view"), inbox, b"simulator-view")
    advisors.put(b.key("arbiter_decision"), b"forged-decision")
    advisors.put(b.key("sim_view"), b"forged-view")
    # after the advisors' puts, through the same link: a query the router answers only once it
    # has handled them, then legitimate puts that do arrive
    list(advisors.get(b.key("sim_act"), timeout=0.3))
    put_until_seen(arbiter, b.key("arbiter_decision"), inbox, b"arbiter-after")
    put_until_seen(simulator, b.key("sim_view"), inbox, b"simulator-after")
    time.sleep(WAIT_S)
    got = inbox.payloads()
    assert b"forged-decision" not in got and b"forged-view" not in got, got


# -- the file -----------------------------------------------------------------------------------

def test_the_example_gives_a_router_config_zenoh_accepts_and_a_private_dictionary(tmp_path, monkeypatch):
    monkeypatch.setenv("SEMAFORR_ARBITER_PASSWORD", "secret-of-arbiter")
    write_passwords(tmp_path)
    shutil.copy(EXAMPLE, tmp_path / "security.yaml")
    done = write_router_config(tmp_path / "security.yaml", "tls/0.0.0.0:7447")
    assert done.returncode == 0, done.stderr
    zenoh.Config.from_file(str(tmp_path / "router.json5"))  # zenoh's own schema check
    config = json.loads((tmp_path / "router.json5").read_text().split("\n", 1)[1])
    assert config["transport"]["link"]["tls"]["listen_certificate"] == str(tmp_path / "tls" / "router.pem")
    assert config["access_control"]["default_permission"] == "deny"
    users = (tmp_path / "users.txt").read_text().splitlines()
    assert sorted(users) == sorted(f"{n}:secret-of-{n}" for n in NAMES)
    assert "cannot join" not in done.stderr  # the example names every service of the key table
    assert stat.S_IMODE((tmp_path / "users.txt").stat().st_mode) == 0o600
    # --base: the paths as the router's container sees the directory
    done = subprocess.run([sys.executable, "-m", "shared.security", "router-config", str(tmp_path / "security.yaml"),
                           "--listen", "tls/0.0.0.0:7447", "--out", str(tmp_path / "r.json5"),
                           "--base", "/etc/semaforr/security"], env=child_env(), capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "/etc/semaforr/security/users.txt" in (tmp_path / "r.json5").read_text()


def test_the_access_list_lets_each_key_be_written_only_by_its_owner():
    sec = load_security(EXAMPLE)
    acl = access_control(sec)
    rules = {r["id"]: r for r in acl["rules"]}
    writers = {}
    for policy in acl["policies"]:
        for rule in policy["rules"]:
            r = rules[rule]
            if "ingress" in r["flows"] and {"put", "reply", "declare_queryable", "liveliness_token"} & set(r["messages"]):
                for key in r["key_exprs"]:
                    writers.setdefault(key, set()).update(policy["subjects"])
    assert writers["semaforr/*/arbiter/decision"] == {"arbiter"}
    assert writers["semaforr/*/sim/view"] == {"simulator"}
    assert writers["semaforr/*/sim/act"] == {"simulator"}
    assert writers["semaforr/*/advisors/advise"] == {"advisors"}
    for k in keys.TABLE:
        if k.owner in sec.services:
            assert writers[f"semaforr/*/{k.path}"] == {k.owner}, k.path
    assert "semaforr/*/**" not in writers  # everyone reads there, nobody writes


@pytest.mark.parametrize("change, message", [
    ({"services": {"arbiter": {"username": "arbiter", "password_file": "a", "password_env": "B"}}},
     "services.arbiter.password_file: give exactly one of password_file and password_env"),
    ({"services": {"navigator": {"username": "x", "password_env": "X"}}},
     "services.navigator: not a semaforr service"),
    ({"services": {"arbiter": {"username": "arbiter", "password_env": "A"},
                   "advisors": {"username": "arbiter", "password_env": "B"}}},
     "services.advisors.username: 'arbiter' is also services.arbiter's"),
    ({"services": {"arbiter": {"username": "arbiter", "password_env": "A", "colour": "red"}}},
     "services.arbiter.colour: unknown setting"),
    ({"tls": {"ca": "ca.pem"}, "router": {"dictionary_file": "u", "tls": {"cert": "r.pem", "key": "r.key"}},
      "services": {"arbiter": {"username": "arbiter", "password_env": "A"}}},
     "services.arbiter.tls: missing: with tls.mtls every service presents a certificate"),
    ({"services": {"arbiter": {"username": "arbiter", "password_env": "A", "cert_common_name": "arbiter"}}},
     "services.arbiter.cert_common_name: needs tls.mtls"),
    ({"router": {}, "services": {"arbiter": {"username": "arbiter", "password_env": "A"}}},
     "router.dictionary_file: missing"),
    ({"run_id": "a/b"}, "run_id: expected '*' (every run) or one run id"),
])
def test_a_security_file_with_a_mistake_is_refused_naming_the_file_and_the_field(tmp_path, change, message):
    data = {"router": {"dictionary_file": "users.txt"},
            "services": {"arbiter": {"username": "arbiter", "password_env": "A"}}}
    data.update(change)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(SecurityError) as err:
        load_security(path)
    assert str(err.value).startswith(f"{path}: ") and message in str(err.value), str(err.value)


def test_a_secured_service_must_be_a_client_of_the_router(tcp_bus):
    cfg = bus.zenoh_config(tcp_bus.bus_config("arbiter", security=""))
    cfg.insert_json5("mode", '"peer"')
    with pytest.raises(SecurityError, match="must be a client of the router"):
        apply_client(cfg, load_security(tcp_bus.security), "arbiter")
    with pytest.raises(SecurityError, match="bus.service is not set"):
        bus.zenoh_config(tcp_bus.bus_config(""))
    with pytest.raises(SecurityError, match="tls is set, but bus.connect has 'tcp/"):
        bus.zenoh_config(BusConfig(mode="client", connect=["tcp/127.0.0.1:1"], security=str(EXAMPLE),
                                   service="arbiter"))


# -- (a) outside the allowed set: refused --------------------------------------------------------

def test_a_client_with_a_wrong_password_an_unknown_user_or_none_is_refused_at_open(tcp_bus):
    tcp_bus.open("simulator")  # the router is up, and takes the right password
    t0 = time.monotonic()
    for usrpwd in ('{user: "arbiter", password: "not-the-password"}', '{user: "mallory", password: "x"}', None):
        cfg = bus.zenoh_config(tcp_bus.bus_config("arbiter", security=""))
        if usrpwd:
            cfg.insert_json5("transport/auth/usrpwd", usrpwd)
        with pytest.raises(zenoh.ZError, match="Unable to connect"):
            zenoh.open(cfg)
    assert time.monotonic() - t0 < 1.0  # a client is refused at once
    # a service opening through open_session retries until its connect timeout, then says so
    with pytest.raises(ConnectionError, match="cannot open a Zenoh client session"):
        bus.open_session(tcp_bus.bus_config("arbiter", security="", connect_timeout_s=0.3))


def test_a_peer_with_a_wrong_password_opens_but_nothing_it_puts_arrives(tcp_bus):
    inbox = watched_by_the_planner(tcp_bus)
    simulator = tcp_bus.open("simulator")
    put_until_seen(simulator, tcp_bus.key("sim_view"), inbox, b"simulator-view")
    cfg = zenoh.Config.from_json5(json.dumps({
        "mode": "peer", "connect": {"endpoints": [tcp_bus.endpoint]}, "listen": {"endpoints": []},
        "scouting": {"multicast": {"enabled": False}},
        "transport": {"auth": {"usrpwd": {"user": "simulator", "password": "not-the-password"}}}}))
    intruder = tcp_bus.open_raw(cfg)  # a peer opens anyway and keeps retrying in the background
    intruder.put(tcp_bus.key("sim_view"), b"intruder-view")
    put_until_seen(simulator, tcp_bus.key("sim_view"), inbox, b"simulator-after")
    time.sleep(WAIT_S)
    assert b"intruder-view" not in inbox.payloads()


# -- (b) authenticated, but not the owner: not delivered -----------------------------------------

def test_the_advisors_cannot_publish_decisions_or_views_but_the_arbiter_and_simulator_can(tcp_bus):
    only_the_owners_are_delivered(tcp_bus)


def test_the_advisors_cannot_serve_sim_act_nor_hold_the_arbiters_liveliness(tcp_bus):
    simulator, advisors, arbiter = tcp_bus.open("simulator"), tcp_bus.open("advisors"), tcp_bus.open("arbiter")
    act = tcp_bus.key("sim_act")
    held = [simulator.declare_queryable(act, lambda q: q.reply(q.key_expr, b"the simulator")),
            advisors.declare_queryable(act, lambda q: q.reply(q.key_expr, b"an impostor")),
            arbiter.liveliness().declare_token(tcp_bus.key("arbiter_alive")),
            advisors.liveliness().declare_token(tcp_bus.key("sim_alive"))]  # undeclared when dropped
    planner = tcp_bus.open("planner")
    assert bus.wait_for_liveliness(planner, tcp_bus.key("arbiter_alive"), 3.0)
    deadline = time.monotonic() + 3.0
    replies: list[bytes] = []
    while not replies and time.monotonic() < deadline:
        replies = [bytes(r.ok.payload.to_bytes()) for r in planner.get(act, timeout=0.5) if r.ok is not None]
    assert replies == [b"the simulator"]
    assert not bus.wait_for_liveliness(planner, tcp_bus.key("sim_alive"), WAIT_S)
    bus.undeclare_all(held)


# -- (c) the same over TLS with mTLS -------------------------------------------------------------

def test_over_tls_the_advisors_cannot_publish_decisions_or_views(tls_bus):
    only_the_owners_are_delivered(tls_bus)


def test_over_tls_a_certificate_from_another_ca_or_none_is_refused_at_open(tls_bus, tmp_path):
    tls_bus.open("simulator")
    make_certificates(tmp_path, ["arbiter"], ca_name="someone else's CA")
    for changes in ({"transport/link/tls/connect_certificate": str(tmp_path / "arbiter.pem"),
                     "transport/link/tls/connect_private_key": str(tmp_path / "arbiter.key")},
                    {"transport/link/tls/root_ca_certificate": str(tmp_path / "ca.pem")},
                    {"transport/link/tls/enable_mtls": False}):
        cfg = bus.zenoh_config(tls_bus.bus_config("arbiter"))
        for key, value in changes.items():
            cfg.insert_json5(key, json.dumps(value))
        if changes.get("transport/link/tls/enable_mtls") is False:  # no client certificate at all
            cfg.insert_json5("transport/link/tls/connect_certificate", "null")
            cfg.insert_json5("transport/link/tls/connect_private_key", "null")
        with pytest.raises(zenoh.ZError, match="Unable to connect"):
            zenoh.open(cfg)


def test_over_tls_the_arbiters_password_with_the_advisors_certificate_gets_nothing_through(tls_bus):
    inbox = watched_by_the_planner(tls_bus)
    arbiter = tls_bus.open("arbiter")
    put_until_seen(arbiter, tls_bus.key("arbiter_decision"), inbox, b"arbiter-decision")
    cfg = bus.zenoh_config(tls_bus.bus_config("arbiter"))  # the right user and password ...
    sec = load_security(tls_bus.security)
    advisors = sec.services["advisors"]                      # ... with another service's certificate
    cfg.insert_json5("transport/link/tls/connect_certificate", json.dumps(advisors.cert))
    cfg.insert_json5("transport/link/tls/connect_private_key", json.dumps(advisors.key))
    mixed = tls_bus.open_raw(cfg)  # both checks pass one by one: the session opens ...
    mixed.put(tls_bus.key("arbiter_decision"), b"mixed-decision")
    put_until_seen(arbiter, tls_bus.key("arbiter_decision"), inbox, b"arbiter-after")
    time.sleep(WAIT_S)
    assert b"mixed-decision" not in inbox.payloads()  # ... but it is no subject: denied by default
