# model_node defaults.  bearing_file empty: the rig bearing shipped with hgb_model.
model_node:
  ros__parameters:
    bearing_file: ''
    grid: 72x24
    injection_model: ''               # the bearing file's feed law (orifice)
    whirl_frequencies: [0.0, 100.0]
    speed_tolerance: 100.0
    pressure_tolerance: 1000.0
    update_rate: 2.0
