# Graph parameters on the rig PC: the hardware backends (NI-DAQmx).  Per-node defaults are
# in each package's config/<node>.yaml; these override them.  SI units, pressures absolute.
# Wiring, clocking and checking each channel: docs/hardware.md.
sensor_node:
  ros__parameters:
    backend: daqmx
    sample_rate: 10000.0          # Hz, the AI sample clock; the encoder counter runs on it too
    block_size: 200               # samples per probe message (the driver's every-N-samples event)
    ambient_pressure: 101325.0
    # the reference DAQ: one NI PCIe-6363 (X series; USB-6363 the same): 32 AI +-10 V 16-bit,
    # 2 MS/s aggregate, 4 AO +-10 V, 4 counters (docs/hardware.md; simulated: rig_daq.nce)
    daqmx.device: Dev1            # its /Dev1/ai/SampleClock clocks the counter
    # the two inductive proximity probes at the disc (x horizontal, y vertical up); their
    # drivers swing 0..-24 V, so each reaches its differential input through a 3:1 divider
    daqmx.probe_channels: [Dev1/ai0, Dev1/ai1]
    daqmx.probe_sensitivity: [2624.67, 2624.67]  # V/m at the DAQ: 7.874 V/mm (the drivers' calibration) / 3
    daqmx.probe_offset: [-3.3333, -3.3333]       # V at the rotor's centred (zero) position: -10 V / 3
    daqmx.probe_range_v: 10.0                    # the AI range, +- V: the 6363's largest
    # the incremental encoder at the shaft end: A/B on the counter's default terminals
    daqmx.encoder_counter: Dev1/ctr0
    daqmx.encoder_pulses: 1024                  # pulses per revolution (X4: 4096 counts)
    # pressure transducers: supply, orifice 1, 2, 3, 4 ('' : not wired, nothing published)
    daqmx.pressure_channels: [Dev1/ai2, '', Dev1/ai3, '', Dev1/ai4]
    daqmx.pressure_scale: [100000.0, 100000.0, 100000.0, 100000.0, 100000.0]   # Pa/V (0-10 V for 0-10 bar)
    daqmx.pressure_offset: [0.0, 0.0, 0.0, 0.0, 0.0]                           # Pa at 0 V
    daqmx.pressure_gauge: true                  # the transducers read gauge: ambient is added
    daqmx.buffer_s: 2.0                         # the driver's buffer, s of samples
injection_node:
  ros__parameters:
    driver: daqmx
    autostart: false              # the operator activates the actuators
    strategy: none
    safe_voltage: 0.0             # V at the piezos: de-energised, the valves closed
    # analog outputs to the piezo amplifiers of orifices 1..4; the voltage limits are set
    # on the channels (the driver's second guard) and every write is clamped to them
    daqmx.ao_channels: [Dev1/ao0, Dev1/ao1, Dev1/ao2, Dev1/ao3]
    daqmx.min_voltage: 0.0
    daqmx.max_voltage: 10.0
    daqmx.volts_per_volt: 0.0833333   # DAQ V per piezo V: 1 / the amplifier's gain of 12
    # the piezo calibration (feed pressure -> piezo voltage), measured on the rig
    piezo.table_pressure: [101325.0, 851325.0]
    piezo.table_voltage: [0.0, 120.0]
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
