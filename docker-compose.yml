# The system so far: a Zenoh router, and the simulator, the HLC explorer and the skeleton planner
# as its clients. The explorer drives the simulator through an exploration and exits; the planner
# keeps answering plans on the skeleton. The advisors and arbiter join in the Navigation issue.
# Choose the world, run id and exploration time with SEMAFORR_WORLD / SEMAFORR_RUN /
# SEMAFORR_MINUTES; the explorer's recording lands in the `data` volume.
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
    command: ["simulator"]

  planner:
    image: semaforr:latest
    depends_on: [zenoh]
    environment:
      <<: *semaforr-env
    command: ["planner"]

  explorer:
    image: semaforr:latest
    depends_on: [simulator, planner]
    environment:
      <<: *semaforr-env
      SEMAFORR_MINUTES: ${SEMAFORR_MINUTES:-20}
      SEMAFORR_RRD: /data/explorer.rrd
    command: ["explorer", "--exit", "--json", "/data/explorer.json"]
    volumes:
      - data:/data

volumes:
  data:
