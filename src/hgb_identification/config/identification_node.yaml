# identification_node defaults.
identification_node:
  ros__parameters:
    window: 8.0
    min_window: 3.0
    update_rate: 1.0
    max_sample_rate: 20000.0
    band_low: 20.0
    band_high: 400.0
    max_order: 30
