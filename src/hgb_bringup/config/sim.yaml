# Graph parameters for the simulated rig (CI, make demo): simulated sensors and actuators.
sensor_node:
  ros__parameters:
    backend: table             # the measured table; "twin" in twin.yaml
    sample_rate: 10000.0
    block_size: 200
    sim.speed_rpm: 4000.0
    sim.impact_period: 2.0
injection_node:
  ros__parameters:
    driver: sim
    autostart: true
    strategy: b               # the paper's b): all four orifices at 400 kPa absolute
model_node:
  ros__parameters:
    injection_model: ''               # the bearing file's feed law (orifice)
identification_node:
  ros__parameters:
    window: 8.0
hgb_graph:                        # not a node: settings of hgb-graph and of the launch file
  ros__parameters:
    discovery_range: LOCALHOST    # fail closed: only this machine; SUBNET to reach the lab network
    static_peers: ['']            # hosts to discover even with LOCALHOST ('' : none)
