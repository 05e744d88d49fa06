# sensor_node defaults (SI units).  The simulated rig's mode table is the paper's
# measured first mode (Tables 3 and 4, experimental columns) over injection
# pressure (Pa, absolute: 4, 6, 8 bar read as 400, 600, 800.5 kPa) and speed (rpm).
sensor_node:
  ros__parameters:
    backend: table
    sample_rate: 10000.0
    block_size: 200
    frame_id: disc_probes
    ambient_pressure: 101325.0
    sim.supply_pressure: 851325.0     # 7.5 bar gauge (the paper, section 2.2.1)
    sim.noise_std: 2.0e-7
    sim.mode_amplitude: 2.0e-6
    sim.unbalance_1x: 6.0e-6
    sim.unbalance_2x: 1.0e-6
    sim.encoder_counts: 1024
    sim.table_pressure: [400.0e+3, 400.0e+3, 400.0e+3, 600.0e+3, 600.0e+3, 600.0e+3, 800.5e+3, 800.5e+3, 800.5e+3]
    sim.table_speed: [2000.0, 4000.0, 6000.0, 2000.0, 4000.0, 6000.0, 2000.0, 4000.0, 6000.0]
    sim.table_frequency: [111.9, 114.0, 116.6, 128.4, 131.3, 132.1, 136.6, 137.5, 138.1]
    sim.table_damping: [0.12, 0.11, 0.11, 0.03, 0.03, 0.03, 0.02, 0.02, 0.02]
