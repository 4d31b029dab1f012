# III-A room classifier: the top two rules of a decision tree learned on k-means clusters of
# Table 1 view features. A view is a room when any rule matches. Generated, do not edit:
#   python -m services.explorer.train_rooms --floors 16 --seed 0 --views-per-floor 250 --eval-floors 8 --stretch-views --out services/explorer/room_rules.yaml
# The views it came from: room_views.csv.gz
format: semaforr-room-rules
version: 1
features: [front_mean, front_max, front_min, left_mean, left_max, right_mean, right_max, view_mean, view_max, view_min,
  view_median, view_std]
rules:
- name: room-1
  conditions:
  - {feature: view_mean, op: '>', threshold: 5.708}
  - {feature: right_max, op: '>', threshold: 0.561}
- name: room-2
  conditions:
  - {feature: view_mean, op: '>', threshold: 5.121}
  - {feature: view_mean, op: <=, threshold: 5.708}
  - {feature: view_min, op: '>', threshold: 1.09}
provenance:
  made_by: python -m services.explorer.train_rooms --floors 16 --seed 0 --views-per-floor 250 --eval-floors 8 --stretch-views
    --out services/explorer/room_rules.yaml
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
    views: 1665
    views_per_floor: 250
    poses: body-reachable free poses (clearance >= robot radius), headings uniform, seeded
    only_stretch_views: true
    truth_counts: {none: 0, hallway: 424, room: 1233, doorway: 8}
    kmeans:
      n_clusters: 2
      n_init: 10
      random_state: 0
      standardised: true
      centres_m:
        cluster-0: {front_mean: 6.98, front_max: 14.136, front_min: 3.063, left_mean: 6.679, left_max: 8.633, right_mean: 6.887,
          right_max: 8.997, view_mean: 6.724, view_max: 18.078, view_min: 1.913, view_median: 6.063, view_std: 3.852}
        cluster-1: {front_mean: 4.402, front_max: 12.938, front_min: 1.842, left_mean: 2.761, left_max: 3.307, right_mean: 2.711,
          right_max: 3.173, view_mean: 3.636, view_max: 14.038, view_min: 1.14, view_median: 2.885, view_std: 2.724}
      sizes: [347, 1318]
      room_share: [0.8105, 0.7268]
    room_cluster: 0
    clusters_vs_truth: {accuracy: 0.3844, room_recall: 0.2255, hallway_recall: 0.8467, balanced_accuracy: 0.5361,
      room_views: 1233, hallway_views: 424, large_room_recall: 0.8962, large_room_views: 289}
    tree: {max_depth: 3, random_state: 0, leaves: 8, agreement_with_clusters: 0.9802}
    rule_leaf_views: [269, 43]
    rules_agreement_with_clusters: 0.9718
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
    views: 820
    truth_counts: {none: 0, hallway: 211, room: 607, doorway: 2}
    learned_rules: {accuracy: 0.3912, room_recall: 0.2257, hallway_recall: 0.8673, balanced_accuracy: 0.5465, room_views: 607,
      hallway_views: 211, large_room_recall: 0.8693, large_room_views: 153}
    authors_rules: {accuracy: 0.3716, room_recall: 0.1532, hallway_recall: 1.0, balanced_accuracy: 0.5766, room_views: 607,
      hallway_views: 211, large_room_recall: 0.4314, large_room_views: 153}
    every_view_a_room: {accuracy: 0.7421, room_recall: 1.0, hallway_recall: 0.0, balanced_accuracy: 0.5, room_views: 607,
      hallway_views: 211, large_room_recall: 1.0, large_room_views: 153}
