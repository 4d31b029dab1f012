# The whole system: a Zenoh router and the five services as its clients. The explorer waits for
# the advisors and the arbiter (they learn from every view), drives the simulator through an
# exploration and exits; the arbiter then runs a task of targets, asking the planner for plans
# and the advisors for their rulings, writes the run's JSON and exits.
# Choose the world, target list, run id and exploration time with SEMAFORR_WORLD /
# SEMAFORR_TARGETS / SEMAFORR_RUN / SEMAFORR_MINUTES; recordings and the result land in the
# `data` volume.
#
#   docker compose up        (validate without an engine: docker-compose config -q)

x-semaforr-env: &semaforr-env
  SEMAFORR_CONNECT: tcp/zenoh:7447
  SEMAFORR_MODE: client
  SEMAFORR_RUN: ${SEMAFORR_RUN:-compose}
  SEMAFORR_WORLD: ${SEMAFORR_WORLD:-office-default}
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

  planner:
    image: semaforr:latest
    depends_on: [zenoh]
    environment:
      <<: *semaforr-env
    command: ["planner"]

  advisors:
    image: semaforr:latest
    depends_on: [simulator]
    environment:
      <<: *semaforr-env
    command: ["advisors"]

  arbiter:
    image: semaforr:latest
    depends_on: [simulator, planner, advisors]
    environment:
      <<: *semaforr-env
      SEMAFORR_TARGETS: ${SEMAFORR_TARGETS:-task-1}
      SEMAFORR_RRD: /data/arbiter.rrd
    command: ["arbiter", "--json", "/data/result.json"]
    volumes:
      - data:/data

  explorer:
    image: semaforr:latest
    depends_on: [simulator, planner, advisors, arbiter]
    environment:
      <<: *semaforr-env
      SEMAFORR_MINUTES: ${SEMAFORR_MINUTES:-20}
      SEMAFORR_WAIT_FOR: advisors,arbiter
      SEMAFORR_RRD: /data/explorer.rrd
    command: ["explorer", "--exit", "--json", "/data/explorer.json"]
    volumes:
      - data:/data

volumes:
  data:
