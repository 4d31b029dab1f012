"""Zenoh's own access control, user/password authentication and TLS, for semaforr.

One YAML file (docs/security.example.yaml, described in docs/SECURITY.md) says who each service
is on the bus: a username and where its password comes from (a file or an environment
variable), and, with TLS, its certificate and key. From it and the key table
(`shared.keys`) come:

- `router_config(security, listen)`: the router's config (a dict, written as JSON5 for the
  eclipse/zenoh image's `--config FILE`): the user/password dictionary, TLS on the listener and
  an access-control list derived from the key table. Every service may only put on the keys it
  publishes, declare queryables on and reply on the keys it serves, and declare the liveliness
  token it owns; everyone may subscribe, query and watch liveliness under `semaforr/<run_id>/`.
- `apply_client(cfg, security, service)`: that service's credentials and TLS in a session config.

The router does the checking, so a secured service must be a client of the router: peers
would link to each other directly, past the router's access control.

Nothing here touches the network. Loading reads the YAML file only; a service's password file
is read (and TLS files are checked to exist) when its credentials are applied, and every
password when the router's dictionary is written.

    python -m shared.security router-config SECURITY.yaml --listen tls/0.0.0.0:7447 \\
        --out router.json5 [--dictionary-out users.txt] [--base /etc/semaforr/security]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

from .keys import OWNERS, PREFIX, TABLE
from .config import ConfigError

# every service that owns a key, in the key table's order
SERVICES: tuple[str, ...] = OWNERS

# what the owner of a key of each kind may send into the router on it
OWNER_MESSAGES = {
    "publisher": ["put", "delete"],
    "queryable": ["declare_queryable", "reply"],
    "liveliness": ["liveliness_token"],
}
# what every service may send into the router under semaforr/<run_id>/
EVERYONE_INGRESS = ["declare_subscriber", "query", "declare_liveliness_subscriber", "liveliness_query"]
# what the router may deliver to every service there (what gets in is already checked)
EVERYONE_EGRESS = ["put", "delete", "query", "reply", "declare_subscriber", "declare_queryable",
                   "liveliness_token", "declare_liveliness_subscriber", "liveliness_query"]


class SecurityError(ConfigError):
    """A security file that cannot be used; the message names the file, the field and the problem."""


@dataclass(frozen=True)
class ServiceIdentity:
    name: str
    username: str = ""
    password_file: str = ""
    password_env: str = ""
    cert: str = ""
    key: str = ""
    cert_common_name: str = ""


@dataclass(frozen=True)
class Tls:
    ca: str
    mtls: bool
    router_cert: str
    router_key: str


@dataclass(frozen=True)
class Security:
    path: str
    run_id: str
    dictionary_file: str
    tls: Tls | None
    services: dict[str, ServiceIdentity]

    def service(self, name: str) -> ServiceIdentity:
        if not name:
            raise SecurityError(f"{self.path}: bus.service is not set: name the service this session is "
                                f"({', '.join(SERVICES)})")
        if name not in self.services:
            what = "no identity in this file" if name in SERVICES else f"not a service (known: {', '.join(SERVICES)})"
            raise SecurityError(f"{self.path}: services.{name}: {what}")
        return self.services[name]


# -- loading ------------------------------------------------------------------------------------

class _Reader:
    """Typed access to one mapping of the file, with errors that name the file and the field."""

    def __init__(self, path: str, where: str, data, allowed: set[str]):
        self.path, self.where = path, where
        if not isinstance(data, dict):
            self.fail("", f"expected a mapping, got {type(data).__name__}")
        unknown = sorted(set(data) - allowed)
        if unknown:
            self.fail(unknown[0], f"unknown setting (known: {', '.join(sorted(allowed))})")
        self.data = data

    def fail(self, field: str, problem: str):
        name = ".".join(filter(None, [self.where, field])) or "top level"
        raise SecurityError(f"{self.path}: {name}: {problem}")

    def str(self, field: str, required: bool = False) -> str:
        value = self.data.get(field)
        if value is None:
            if required:
                self.fail(field, "missing")
            return ""
        if not isinstance(value, str) or not value.strip():
            self.fail(field, f"expected a non-empty string, got {value!r}")
        return value

    def bool(self, field: str, default: bool) -> bool:
        value = self.data.get(field, default)
        if not isinstance(value, bool):
            self.fail(field, f"expected true or false, got {value!r}")
        return value

    def mapping(self, field: str, allowed: set[str], required: bool = False) -> _Reader | None:
        if field not in self.data:
            if required:
                self.fail(field, "missing")
            return None
        return _Reader(self.path, ".".join(filter(None, [self.where, field])), self.data[field], allowed)


def _resolve(base: Path, value: str) -> str:
    return str(base / value) if value and not os.path.isabs(value) else value


def load_security(path: str | Path, base: str | Path | None = None) -> Security:
    """Read and check a security file. Relative paths in it are relative to its own directory, or
    to `base` (where another machine or container sees that directory)."""
    path = str(path)
    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except FileNotFoundError:
        raise SecurityError(f"{path}: no such security file") from None
    except yaml.YAMLError as exc:
        raise SecurityError(f"{path}: not valid YAML: {exc}") from None
    root = Path(base) if base is not None else Path(path).resolve().parent
    top = _Reader(path, "", data, {"version", "run_id", "tls", "router", "services"})
    if top.data.get("version", 1) != 1:
        top.fail("version", f"only version 1 is known, got {top.data['version']!r}")
    run_id = top.data.get("run_id", "*")
    if run_id != "*" and (not isinstance(run_id, str) or not run_id or any(c in run_id for c in "/*$?#")):
        top.fail("run_id", f"expected '*' (every run) or one run id free of / * $ ? #, got {run_id!r}")

    tls_r = top.mapping("tls", {"ca", "mtls"})
    router = top.mapping("router", {"dictionary_file", "tls"}) or _Reader(path, "router", {}, set())
    tls = None
    if tls_r is not None:
        router_tls = router.mapping("tls", {"cert", "key"}, required=True)
        tls = Tls(ca=_resolve(root, tls_r.str("ca", required=True)), mtls=tls_r.bool("mtls", True),
                  router_cert=_resolve(root, router_tls.str("cert", required=True)),
                  router_key=_resolve(root, router_tls.str("key", required=True)))
    elif router.mapping("tls", {"cert", "key"}) is not None:
        router.fail("tls", "set, but there is no top-level tls section (with the CA) to go with it")

    services_data = top.data.get("services")
    if not isinstance(services_data, dict) or not services_data:
        top.fail("services", f"expected a mapping from service ({', '.join(SERVICES)}) to its identity")
    services: dict[str, ServiceIdentity] = {}
    for name, entry in services_data.items():
        if name not in SERVICES:
            top.fail(f"services.{name}", f"not a semaforr service (known: {', '.join(SERVICES)})")
        services[name] = _service(path, root, name, entry, tls)
    owners: dict[str, str] = {}
    for s in services.values():
        if s.username and s.username in owners:
            top.fail(f"services.{s.name}.username", f"{s.username!r} is also services.{owners[s.username]}'s: "
                                                    "each service needs a username of its own")
        owners[s.username] = s.name
    dictionary_file = router.str("dictionary_file")
    if any(s.username for s in services.values()) and not dictionary_file:
        router.fail("dictionary_file", "missing: the router needs it to check the services' passwords")
    return Security(path=path, run_id=run_id, dictionary_file=_resolve(root, dictionary_file), tls=tls,
                    services=services)


def _service(path: str, root: Path, name: str, entry, tls: Tls | None) -> ServiceIdentity:
    r = _Reader(path, f"services.{name}", entry if entry is not None else {},
                {"username", "password_file", "password_env", "tls", "cert_common_name"})
    username = r.str("username")
    if username and (":" in username or username != username.strip() or any(c.isspace() for c in username)):
        r.fail("username", f"{username!r}: no colons or spaces (the router's dictionary is user:password lines)")
    password_file, password_env = r.str("password_file"), r.str("password_env")
    if username and bool(password_file) == bool(password_env):
        r.fail("password_file", "give exactly one of password_file and password_env")
    if not username and (password_file or password_env):
        r.fail("username", "missing: a password needs a username")
    cert = key = ""
    svc_tls = r.mapping("tls", {"cert", "key"})
    if svc_tls is not None:
        if tls is None:
            r.fail("tls", "set, but there is no top-level tls section (with the CA) to go with it")
        cert, key = svc_tls.str("cert", required=True), svc_tls.str("key", required=True)
    elif tls is not None and tls.mtls:
        r.fail("tls", "missing: with tls.mtls every service presents a certificate (cert and key)")
    common_name = r.str("cert_common_name")
    if common_name and not (tls and tls.mtls):
        r.fail("cert_common_name", "needs tls.mtls: the router sees a client's certificate only with mTLS")
    if not username and not common_name:
        r.fail("username", "missing: a service is known by a username, a cert_common_name, or both")
    return ServiceIdentity(name=name, username=username, password_file=_resolve(root, password_file),
                           password_env=password_env, cert=_resolve(root, cert), key=_resolve(root, key),
                           cert_common_name=common_name)


# -- secrets ------------------------------------------------------------------------------------

def password(security: Security, service: ServiceIdentity) -> str:
    """The service's password, from its file (one line; the trailing newline is dropped) or its
    environment variable."""
    where = f"{security.path}: services.{service.name}"
    if service.password_env:
        value = os.environ.get(service.password_env)
        if value is None:
            raise SecurityError(f"{where}.password_env: the environment variable {service.password_env} is not set")
        source = f"${service.password_env}"
    else:
        try:
            value = Path(service.password_file).read_text(encoding="utf-8").rstrip("\r\n")
        except OSError as exc:
            raise SecurityError(f"{where}.password_file: cannot read {service.password_file}: "
                                f"{exc.strerror or exc}") from None
        source = service.password_file
    if not value:
        raise SecurityError(f"{where}: the password in {source} is empty")
    if value != value.strip() or "\n" in value or "\r" in value:
        raise SecurityError(f"{where}: the password in {source} has surrounding spaces or several lines "
                            "(the router's dictionary would not match it)")
    return value


def dictionary(security: Security) -> str:
    """The router's user/password dictionary: one `user:password` line per service."""
    return "".join(f"{s.username}:{password(security, s)}\n" for s in security.services.values() if s.username)


# -- the access-control list ---------------------------------------------------------------------

def _key(security: Security, suffix: str) -> str:
    return f"{PREFIX}/{security.run_id}/{suffix}"


def access_control(security: Security) -> dict:
    """Zenoh's `access_control` section, derived from the key table: deny by default; each
    service's own keys as its publisher, server and liveliness owner; reading for everyone."""
    rules = [
        {"id": "everyone-ingress", "permission": "allow", "flows": ["ingress"], "messages": EVERYONE_INGRESS,
         "key_exprs": [_key(security, "**")]},
        {"id": "everyone-egress", "permission": "allow", "flows": ["egress"], "messages": EVERYONE_EGRESS,
         "key_exprs": [_key(security, "**")]},
    ]
    subjects, policies = [], [{"id": "everyone", "rules": ["everyone-ingress", "everyone-egress"],
                               "subjects": list(security.services)}]
    for name, ident in security.services.items():
        subject = {"id": name}
        if ident.username:
            subject["usernames"] = [ident.username]
        if ident.cert_common_name:
            subject["cert_common_names"] = [ident.cert_common_name]
        subjects.append(subject)
        own = []
        for kind, messages in OWNER_MESSAGES.items():
            keys = [_key(security, k.path) for k in TABLE if k.owner == name and k.kind == kind]
            if keys:
                own.append(f"{name}-{kind}")
                rules.append({"id": own[-1], "permission": "allow", "flows": ["ingress"], "messages": messages,
                              "key_exprs": keys})
        if own:
            policies.append({"id": name, "rules": own, "subjects": [name]})
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
            "policies": policies}


# -- session configs ----------------------------------------------------------------------------

def _check_endpoints(security: Security, endpoints: list[str], field: str) -> None:
    for ep in endpoints:
        if security.tls is not None and not ep.startswith("tls/"):
            raise SecurityError(f"{security.path}: tls is set, but {field} has {ep!r}: use tls/host:port")
        if security.tls is None and ep.startswith("tls/"):
            raise SecurityError(f"{security.path}: {field} has {ep!r}, but the file has no tls section")


def router_config(security: Security, listen: str | list[str]) -> dict:
    """The router's config: listen endpoints, no multicast scouting, the user/password dictionary
    (a path: write it with `dictionary`), TLS on the listener and the access-control list."""
    endpoints = [listen] if isinstance(listen, str) else list(listen)
    if not endpoints:
        raise SecurityError(f"{security.path}: the router needs a listen endpoint")
    _check_endpoints(security, endpoints, "the router's listen")
    transport: dict = {}
    if security.dictionary_file:
        transport["auth"] = {"usrpwd": {"dictionary_file": security.dictionary_file}}
    if security.tls is not None:
        t = security.tls
        transport["link"] = {"protocols": ["tls"],
                             "tls": {"root_ca_certificate": t.ca, "listen_certificate": t.router_cert,
                                     "listen_private_key": t.router_key, "enable_mtls": t.mtls}}
    return {"mode": "router", "listen": {"endpoints": endpoints}, "scouting": {"multicast": {"enabled": False}},
            "transport": transport, "access_control": access_control(security)}


def apply_client(cfg, security: Security, service_name: str):
    """Put the service's username, password and TLS files into a client session config (a
    `zenoh.Config` already given its mode and endpoints). Returns the config."""
    ident = security.service(service_name)
    mode = json.loads(cfg.get_json("mode"))
    if mode == "router":
        raise SecurityError(f"{security.path}: bus.mode is 'router': a router takes the file as "
                            "`semaforr router --security FILE`, or a config from `router-config`")
    if mode != "client":
        raise SecurityError(f"{security.path}: bus.mode is {mode!r}: a secured service must be a client of the "
                            "router (peers link to each other directly, past its access control)")
    _check_endpoints(security, json.loads(cfg.get_json("connect/endpoints")), "bus.connect")
    if ident.username:
        cfg.insert_json5("transport/auth/usrpwd/user", json.dumps(ident.username))
        cfg.insert_json5("transport/auth/usrpwd/password", json.dumps(password(security, ident)))
    if security.tls is not None:
        files = {"tls.ca": security.tls.ca}
        if security.tls.mtls:
            files |= {f"services.{ident.name}.tls.cert": ident.cert, f"services.{ident.name}.tls.key": ident.key}
        for field, file in files.items():
            if not os.path.isfile(file):
                raise SecurityError(f"{security.path}: {field}: no such file {file}")
        cfg.insert_json5("transport/link/protocols", '["tls"]')
        cfg.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(security.tls.ca))
        if security.tls.mtls:
            cfg.insert_json5("transport/link/tls/enable_mtls", "true")
            cfg.insert_json5("transport/link/tls/connect_certificate", json.dumps(ident.cert))
            cfg.insert_json5("transport/link/tls/connect_private_key", json.dumps(ident.key))
    return cfg


# -- command line -------------------------------------------------------------------------------

def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m shared.security", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    rc = sub.add_parser("router-config", help="write the router's JSON5 config (eclipse/zenoh --config FILE)")
    rc.add_argument("security", help="the security YAML")
    rc.add_argument("--listen", action="append", required=True, help="endpoint, e.g. tls/0.0.0.0:7447 (repeatable)")
    rc.add_argument("--out", required=True, help="the router config to write, e.g. router.json5")
    rc.add_argument("--dictionary-out", default="",
                    help="also write the user:password dictionary here, from each service's password source")
    rc.add_argument("--base", default=None,
                    help="where the router sees the security file's directory (paths in the config are made "
                         "from it), e.g. /etc/semaforr/security")
    args = p.parse_args(argv)
    try:
        here = load_security(args.security)
        there = load_security(args.security, base=args.base) if args.base else here
        config = router_config(there, args.listen)
        if args.dictionary_out:
            text = dictionary(here)
            fd = os.open(args.dictionary_out, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
    except SecurityError as exc:
        print(f"security: error: {exc}", file=sys.stderr)
        return 2
    Path(args.out).write_text(f"// written by python -m shared.security from {args.security}; do not edit\n"
                              + json.dumps(config, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.out}" + (f" and {args.dictionary_out}" if args.dictionary_out else ""))
    missing = [n for n in SERVICES if n not in here.services]
    if missing:
        print(f"note: no identity for {', '.join(missing)} in {args.security}: it cannot join", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
