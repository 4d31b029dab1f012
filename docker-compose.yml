# The system so far: a Zenoh router and the simulator as its client, driven by the scripted
# wanderer until the explorer, planner, advisors and arbiter exist. Choose the world and run id
# with SEMAFORR_WORLD / SEMAFORR_RUN; the recording lands in the `data` volume.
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

  wanderer:
    image: semaforr:latest
    depends_on: [simulator]
    environment:
      <<: *semaforr-env
      SEMAFORR_STEPS: "600"
    command: ["wander"]

volumes:
  data:
