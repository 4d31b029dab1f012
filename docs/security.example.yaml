# semaforr security: who each service is on the Zenoh bus (docs/SECURITY.md).
#
# Relative paths are relative to this file's directory. In docker compose that directory is
# mounted at /etc/semaforr/security in every container, so the same file serves all of them;
# `python -m shared.security router-config ... --base /etc/semaforr/security` writes the
# router's config with the paths as the router container sees them.
#
# What each service may do is not written here: it comes from the key table in shared/bus.py
# (only the simulator publishes sim/view and serves sim/act, only the arbiter publishes
# arbiter/decision, ...). tests/integration/test_security.py loads this very file.
version: 1

# The access control covers semaforr/<run_id>/...; "*" = every run.
run_id: "*"

# TLS on every link to the router. Leave the section out for plain TCP (the passwords then
# cross the network in the clear: only on a network you trust).
tls:
  ca: tls/ca.pem          # the CA that signed the router's and the services' certificates
  mtls: true              # services present certificates too (default true with tls)

router:
  # user:password lines, one per service; `router-config --dictionary-out` writes it from the
  # password sources below. Keep it readable by the router only.
  dictionary_file: users.txt
  tls:
    cert: tls/router.pem  # its subject alternative names must include the host services dial (zenoh)
    key: tls/router.key

services:
  simulator:
    username: simulator
    password_file: passwords/simulator   # one line; the trailing newline is dropped
    cert_common_name: simulator          # with mtls: the certificate's CN must be this as well
    tls:
      cert: tls/simulator.pem
      key: tls/simulator.key
  explorer:
    username: explorer
    password_file: passwords/explorer
    cert_common_name: explorer
    tls:
      cert: tls/explorer.pem
      key: tls/explorer.key
  planner:
    username: planner
    password_file: passwords/planner
    cert_common_name: planner
    tls:
      cert: tls/planner.pem
      key: tls/planner.key
  advisors:
    username: advisors
    password_file: passwords/advisors
    cert_common_name: advisors
    tls:
      cert: tls/advisors.pem
      key: tls/advisors.key
  arbiter:
    username: arbiter
    password_env: SEMAFORR_ARBITER_PASSWORD   # or from the environment
    cert_common_name: arbiter
    tls:
      cert: tls/arbiter.pem
      key: tls/arbiter.key
  recorder:                              # `semaforr record`: reads everything, writes only its own keys
    username: recorder
    password_file: passwords/recorder
    cert_common_name: recorder
    tls:
      cert: tls/recorder.pem
      key: tls/recorder.key
