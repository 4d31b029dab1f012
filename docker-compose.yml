# The whole system: a Zenoh router and one container per service, each a client of the router.
# The explorer waits for the advisors, the arbiter and the recorder (they take every view),
# drives the simulator through an exploration and exits; the arbiter then runs a task of
# targets, asking the planner for plans and the advisors for their rulings, writes the run's
# JSON and publishes it; every service ends when that result is out, so `docker compose up`
# returns with everything on the `data` volume:
#   /data/result.json (the run), /data/result.png (the run as a picture), /data/run.mcap (every sample on the bus, MCAP),
#   /data/*.rrd (each service's Rerun recording), /data/*.journal (what a restart resumes from).
# A service that crashes is started again (`restart: on-failure`) and takes up where it was:
# the explorer and the advisors from the simulator's views (and the advisors' journal), the
# arbiter from its journal, the planner from a skeleton snapshot (SEMAFORR_RESUME=1).
# Choose the world, the targets, the run id and the exploration time with SEMAFORR_WORLD /
# SEMAFORR_TARGETS / SEMAFORR_RUN / SEMAFORR_MINUTES.
#
#   docker compose up        (validate without an engine: docker-compose config -q)
#   access control and TLS: docs/SECURITY.md

x-semaforr-env: &semaforr-env
  SEMAFORR_CONNECT: tcp/zenoh:7447
  SEMAFORR_MODE: client
  SEMAFORR_RUN: ${SEMAFORR_RUN:-compose}
  SEMAFORR_WORLD: ${SEMAFORR_WORLD:-office-default}
  SEMAFORR_UNTIL_RESULT: "1"
  SEMAFORR_RESUME: "1"
  RERUN_ANALYTICS: "0"

services:
  zenoh:
    image: eclipse/zenoh:1.10.2
    command: ["--listen", "tcp/0.0.0.0:7447", "--no-multicast-scouting"]
    ports:
      - "7447:7447"

  simulator:
    build: .
    image: semaforr:latest
    depends_on: [zenoh]
    environment:
      <<: *semaforr-env
      SEMAFORR_RRD: /data/simulator.rrd
    command: ["simulator"]
    volumes:
      - data:/data

  recorder:
    image: semaforr:latest
    depends_on: [simulator]
    restart: on-failure
    environment:
      <<: *semaforr-env
      SEMAFORR_RECORD: /data/run.mcap
    command: ["record"]
    volumes:
      - data:/data

  planner:
    image: semaforr:latest
    depends_on: [zenoh]
    restart: on-failure
    environment:
      <<: *semaforr-env
    command: ["planner"]

  advisors:
    image: semaforr:latest
    depends_on: [simulator]
    restart: on-failure
    environment:
      <<: *semaforr-env
      SEMAFORR_ADVISORS_JOURNAL: /data/advisors.journal
    command: ["advisors"]
    volumes:
      - data:/data

  arbiter:
    image: semaforr:latest
    depends_on: [simulator, planner, advisors]
    restart: on-failure
    environment:
      <<: *semaforr-env
      SEMAFORR_TARGETS: ${SEMAFORR_TARGETS:-task-1}
      SEMAFORR_RRD: /data/arbiter.rrd
      SEMAFORR_JOURNAL: /data/arbiter.journal
    command: ["arbiter", "--json", "/data/result.json", "--png", "/data/result.png"]
    volumes:
      - data:/data

  explorer:
    image: semaforr:latest
    depends_on: [simulator, planner, advisors, arbiter, recorder]
    restart: on-failure
    environment:
      <<: *semaforr-env
      SEMAFORR_MINUTES: ${SEMAFORR_MINUTES:-20}
      SEMAFORR_WAIT_FOR: advisors,arbiter,recorder
      SEMAFORR_RRD: /data/explorer.rrd
    command: ["explorer", "--exit", "--json", "/data/explorer.json"]
    volumes:
      - data:/data

volumes:
  data:
