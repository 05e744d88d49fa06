# identification_node defaults.
identification_node:
  ros__parameters:
    window: 4.0
    update_rate: 1.0
    max_sample_rate: 20000.0
