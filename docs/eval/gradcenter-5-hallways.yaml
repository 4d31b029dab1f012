# Hand labels of GCWorld's main hallways (CUNY Graduate Center, 5th floor; the paper's GCWorld),
# for scoring exploration with `semaforr explore ../shared/worlds/gradcenter-5 --truth THIS_FILE`.
# Not a world: only the `areas` list. Each rectangle spans a hallway's clear width around the
# centreline found by sampling the exact distance to the walls (clearance >= 0.69 m along it),
# and runs between the hallways it meets. Labelled by eye from `semaforr world show`; the paper's
# Figure 1 is not in the source we have, so these eight are ours, not necessarily the authors'.
areas:
  - {kind: hallway, name: north,            rect: [16.0, 50.8, 80.0, 52.7]}
  - {kind: hallway, name: west,             rect: [16.0, 17.0, 18.1, 52.7]}
  - {kind: hallway, name: middle,           rect: [41.3, 17.0, 43.5, 50.8]}
  - {kind: hallway, name: east,             rect: [77.9, 17.0, 80.1, 60.0]}
  - {kind: hallway, name: inner-north,      rect: [43.5, 39.3, 77.9, 41.5]}
  - {kind: hallway, name: inner-south,      rect: [43.5, 28.4, 77.9, 30.5]}
  - {kind: hallway, name: south,            rect: [16.0, 17.0, 91.0, 19.1]}
  - {kind: hallway, name: elevator-lobby,   rect: [18.1, 33.8, 41.3, 36.0]}
