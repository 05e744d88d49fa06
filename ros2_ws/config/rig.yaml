# Graph parameters on the rig PC (hardware backends).  Per-node defaults are in
# each package's config/<node>.yaml; these override them.  SI units, pressures absolute.
sensor_node:
  ros__parameters:
    backend: hardware
    sample_rate: 10000.0
    block_size: 200
injection_node:
  ros__parameters:
    driver: hardware
    autostart: false          # the operator activates the actuators
    strategy: none
model_node:
  ros__parameters:
    injection_model: paper
identification_node:
  ros__parameters:
    window: 8.0
