# Graph parameters for the digital twin (make demo): sensor_node simulates the rig with the
# rotor-bearing model itself (hgb_model.twin), so the identified modes can be compared with
# model_node's prediction at any strategy and speed.  SI units, pressures absolute.
sensor_node:
  ros__parameters:
    backend: twin
    sample_rate: 10000.0
    block_size: 200
    sim.speed_rpm: 4000.0
    twin.ramp_rpm_per_s: 0.0       # > 0: sim.speed_rpm is reached at this rate
    twin.unbalance_gmm: 2.0
    twin.forcing: 0.05
    twin.rotor_file: ''            # the twin's truth; give it other files than model_node's
    twin.bearing_file: ''          # to watch the comparison find the difference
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
