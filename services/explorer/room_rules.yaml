# III-A room classifier: the top two rules of a decision tree learned on k-means clusters of
# Table 1 view features. A view is a room when any rule matches. Generated, do not edit:
#   python -m services.explorer.train_rooms --floors 16 --seed 0 --views-per-floor 250 --eval-floors 8 --out services/explorer/room_rules.yaml
# The views it came from: room_views.csv.gz
format: semaforr-room-rules
version: 1
features: [front_mean, front_max, front_min, left_mean, left_max, right_mean, right_max, view_mean, view_max, view_min,
  view_median, view_std]
rules:
- name: room-1
  conditions:
  - {feature: view_mean, op: <=, threshold: 4.256}
  - {feature: view_max, op: <=, threshold: 18.652}
  - {feature: view_std, op: <=, threshold: 3.164}
- name: room-2
  conditions:
  - {feature: view_mean, op: <=, threshold: 4.256}
  - {feature: view_max, op: '>', threshold: 18.652}
  - {feature: front_mean, op: <=, threshold: 4.117}
provenance:
  made_by: python -m services.explorer.train_rooms --floors 16 --seed 0 --views-per-floor 250 --eval-floors 8 --out
    services/explorer/room_rules.yaml
  method: 'III-A: k-means (k=2) on standardised Table 1 features of unlabelled views; the cluster whose views stand
    in rooms more often (generator truth, doorways excluded) is ''room''; a decision tree (depth 3) on the raw features
    learns the cluster labels; its top two rules are kept.'
  top_two: the tree's root-to-leaf paths predicting 'room', ranked by training views reaching the leaf; repeated
    conditions on one feature merged to the tightest; thresholds rounded to mm
  training:
    floors:
    - seed: 0
      width_m: 110.0
      height_m: 70.0
      options: {}
    - seed: 1
      width_m: 80.0
      height_m: 50.0
      options: {irregular: false}
    - seed: 2
      width_m: 60.0
      height_m: 40.0
      options: {large_rooms: 2}
    - seed: 3
      width_m: 90.0
      height_m: 60.0
      options:
        hall_width_m: [2.4, 3.6]
    - seed: 4
      width_m: 50.0
      height_m: 36.0
      options:
        room_side_m: [5.0, 10.0]
    - seed: 5
      width_m: 70.0
      height_m: 45.0
      options: {hall_posts: 0, room_door_p: 0.3}
    - seed: 6
      width_m: 110.0
      height_m: 70.0
      options: {}
    - seed: 7
      width_m: 80.0
      height_m: 50.0
      options: {irregular: false}
    - seed: 8
      width_m: 60.0
      height_m: 40.0
      options: {large_rooms: 2}
    - seed: 9
      width_m: 90.0
      height_m: 60.0
      options:
        hall_width_m: [2.4, 3.6]
    - seed: 10
      width_m: 50.0
      height_m: 36.0
      options:
        room_side_m: [5.0, 10.0]
    - seed: 11
      width_m: 70.0
      height_m: 45.0
      options: {hall_posts: 0, room_door_p: 0.3}
    - seed: 12
      width_m: 110.0
      height_m: 70.0
      options: {}
    - seed: 13
      width_m: 80.0
      height_m: 50.0
      options: {irregular: false}
    - seed: 14
      width_m: 60.0
      height_m: 40.0
      options: {large_rooms: 2}
    - seed: 15
      width_m: 90.0
      height_m: 60.0
      options:
        hall_width_m: [2.4, 3.6]
    views: 4000
    views_per_floor: 250
    poses: body-reachable free poses (clearance >= robot radius), headings uniform, seeded
    only_stretch_views: false
    truth_counts: {none: 0, hallway: 583, room: 3406, doorway: 11}
    kmeans:
      n_clusters: 2
      n_init: 10
      random_state: 0
      standardised: true
      centres_m:
        cluster-0: {front_mean: 2.87, front_max: 5.707, front_min: 1.627, left_mean: 2.896, left_max: 3.406, right_mean: 2.898,
          right_max: 3.387, view_mean: 2.911, view_max: 8.78, view_min: 1.158, view_median: 2.464, view_std: 1.734}
        cluster-1: {front_mean: 5.432, front_max: 14.523, front_min: 2.284, left_mean: 5.151, left_max: 6.909, right_mean: 5.349,
          right_max: 7.225, view_mean: 5.231, view_max: 19.834, view_min: 1.475, view_median: 4.146, view_std: 3.944}
      sizes: [3073, 927]
      room_share: [0.9417, 0.5609]
    room_cluster: 0
    clusters_vs_truth: {accuracy: 0.8258, room_recall: 0.8485, hallway_recall: 0.693, balanced_accuracy: 0.7708,
      room_views: 3406, hallway_views: 583, large_room_recall: 0.1432, large_room_views: 370}
    tree: {max_depth: 3, random_state: 0, leaves: 8, agreement_with_clusters: 0.9627}
    rule_leaf_views: [2852, 177]
    rules_agreement_with_clusters: 0.9407
  evaluation:
    floors:
    - seed: 500
      width_m: 110.0
      height_m: 70.0
      options: {}
    - seed: 501
      width_m: 80.0
      height_m: 50.0
      options: {irregular: false}
    - seed: 502
      width_m: 60.0
      height_m: 40.0
      options: {large_rooms: 2}
    - seed: 503
      width_m: 90.0
      height_m: 60.0
      options:
        hall_width_m: [2.4, 3.6]
    - seed: 504
      width_m: 50.0
      height_m: 36.0
      options:
        room_side_m: [5.0, 10.0]
    - seed: 505
      width_m: 70.0
      height_m: 45.0
      options: {hall_posts: 0, room_door_p: 0.3}
    - seed: 506
      width_m: 110.0
      height_m: 70.0
      options: {}
    - seed: 507
      width_m: 80.0
      height_m: 50.0
      options: {irregular: false}
    views: 2000
    truth_counts: {none: 0, hallway: 279, room: 1715, doorway: 6}
    learned_rules: {accuracy: 0.7999, room_recall: 0.8222, hallway_recall: 0.6631, balanced_accuracy: 0.7427, room_views: 1715,
      hallway_views: 279, large_room_recall: 0.1462, large_room_views: 212}
    authors_rules: {accuracy: 0.1936, room_recall: 0.0624, hallway_recall: 1.0, balanced_accuracy: 0.5312, room_views: 1715,
      hallway_views: 279, large_room_recall: 0.3632, large_room_views: 212}
    every_view_a_room: {accuracy: 0.8601, room_recall: 1.0, hallway_recall: 0.0, balanced_accuracy: 0.5, room_views: 1715,
      hallway_views: 279, large_room_recall: 1.0, large_room_views: 212}
