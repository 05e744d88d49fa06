"""The NI-DAQmx backends against a fake at the task boundary that replays recorded
voltages (fake_nidaqmx): block assembly on one clock, volts to SI per channel, the
encoder's 32-bit count unwrapped, an overrun as an ERROR, a restart and a gap in
index (never a silent resample), and the actuator outputs clamped on the channel
and in the driver, with the safe voltage written on close.  The real module's
import path without NI's driver fails cleanly, in one line."""
import numpy as np
import pytest
from fake_nidaqmx import FakeDevice

from hgb_injection.daqmx_driver import DaqmxDriver
from hgb_sensors.daqmx import COUNTER_WRAP, DaqAcquisition, DaqConfig, DaqConfigError, EncoderUnwrap

FS, N = 10000.0, 200
CFG = DaqConfig(sample_rate=FS, block_size=N, probe_channels=('Dev1/ai0', 'Dev1/ai1'),
                probe_sensitivity=(7874.0, 7000.0), probe_offset=(-10.0, -9.5), encoder_counter='Dev1/ctr0',
                encoder_pulses=1024, pressure_channels=('Dev1/ai2', '', 'Dev1/ai3', '', ''),
                pressure_scale=(1e5, 1e5, 2e5, 1e5, 1e5), pressure_offset=(0.0, 0, -5e4, 0, 0), pressure_gauge=True)
SAMPLES = 40000


def recorded(speed_rpm=6000.0, start_ticks=COUNTER_WRAP - 3000):
    """Voltages whose x encodes the hardware sample number k: x = k nm, y = -2k nm."""
    k = np.arange(SAMPLES, dtype=float)
    x, y = k * 1e-9, -2 * k * 1e-9
    volts = {'Dev1/ai0': CFG.probe_offset[0] + CFG.probe_sensitivity[0] * x,
             'Dev1/ai1': CFG.probe_offset[1] + CFG.probe_sensitivity[1] * y,
             'Dev1/ai2': np.full(SAMPLES, 7.5),            # 7.5 bar gauge supply
             'Dev1/ai3': np.full(SAMPLES, 2.25)}           # orifice 2: 2.25 V x 2 bar/V - 0.5 bar
    counts_per_s = speed_rpm / 60 * CFG.counts_per_rev
    ticks = (start_ticks + np.floor(k / FS * counts_per_s)) % COUNTER_WRAP
    return volts, ticks


def test_blocks_on_one_clock_scaled_and_unwrapped():
    volts, ticks = recorded()
    dev = FakeDevice(volts, ticks)
    acq = DaqAcquisition(CFG, dev.module())
    acq.start()
    ai = next(t for t in dev.tasks if t.ai)
    ci = next(t for t in dev.tasks if t.ci)
    assert ci.clock_source == '/Dev1/ai/SampleClock' and ci.ci == [('Dev1/ctr0', 1024)]
    assert ai.ai == ['Dev1/ai0', 'Dev1/ai1', 'Dev1/ai2', 'Dev1/ai3'] and ai.every == N
    dev.tick(10 * N)
    blocks = acq.take()
    assert [b.first_index for b in blocks] == list(range(0, 10 * N, N))
    for b in blocks:
        k = b.first_index + np.arange(N)
        assert np.allclose(b.x, k * 1e-9, rtol=0, atol=1e-15) and np.allclose(b.y, -2 * k * 1e-9, atol=1e-15)
    # the encoder passed its 32-bit wrap in these blocks: the angle is continuous and the speed right
    assert all(b.speed_rpm == pytest.approx(6000.0, rel=2e-3) for b in blocks)
    cont = np.unwrap(np.concatenate([b.angle for b in blocks]))
    step = np.diff(cont)
    count = 2 * np.pi / CFG.counts_per_rev
    assert np.all(np.abs(step - 2 * np.pi * 100.0 / FS) <= count + 1e-12)       # 100 rev/s, +- one count
    assert all(bool(np.all((b.angle >= 0) & (b.angle < 2 * np.pi))) for b in blocks)
    p = blocks[-1].pressures
    assert p[0] == pytest.approx(7.5e5 + 101325.0) and p[2] == pytest.approx(2.25 * 2e5 - 5e4 + 101325.0)
    assert np.isnan(p[1]) and np.isnan(p[3]) and np.isnan(p[4])      # not wired: not invented
    acq.stop()
    assert not dev.tasks


def test_encoder_unwrap_across_the_register_wrap():
    u = EncoderUnwrap(4096)
    ticks = (COUNTER_WRAP - 10 + np.arange(40)) % COUNTER_WRAP
    a = np.concatenate([u(ticks[:20]), u(ticks[20:])])
    assert np.allclose(np.diff(a), 2 * np.pi / 4096)
    back = (COUNTER_WRAP + 5 - np.arange(20)) % COUNTER_WRAP          # turning backwards through 0
    u2 = EncoderUnwrap(4096)
    assert np.allclose(np.diff(u2(back)), -2 * np.pi / 4096)


def test_overrun_is_an_error_a_restart_and_a_gap_never_a_resample(monkeypatch):
    # the restart's gap is the wall time it took at the sample rate plus the lost block:
    # the fake hardware's clock stands still during the restart, so the wall clock must too
    # (with the real one, a loaded machine made the gap 2N + 1 now and then)
    import types

    import hgb_sensors.daqmx as daqmx_module
    monkeypatch.setattr(daqmx_module, 'time', types.SimpleNamespace(monotonic=lambda: 1000.0))
    volts, ticks = recorded()
    dev = FakeDevice(volts, ticks)
    acq = DaqAcquisition(CFG, dev.module())
    acq.start()
    dev.tick(5 * N)
    dev.fail_next_read = -200279                         # DAQmx: samples no longer available
    dev.tick(N)
    dev.tick(5 * N)
    blocks = acq.take()
    st = acq.status
    assert st.overruns == 1 and st.restarts == 1 and 'buffer overrun (-200279)' in st.error
    idx = [b.first_index for b in blocks]
    assert idx[:5] == list(range(0, 5 * N, N))
    assert idx[5] - idx[4] == 2 * N and st.lost_samples == N              # the lost block is a gap in index
    for b in blocks:                                                      # every sample says its true number
        assert np.allclose(b.x / 1e-9, b.first_index + np.arange(N), atol=1e-6)
    assert dev.starts == 4                                                # AI and counter, twice


def test_config_errors_are_named():
    p = {'daqmx.device': 'Dev1', 'sample_rate': FS, 'block_size': N, 'daqmx.probe_channels': ['Dev1/ai0'],
         'daqmx.probe_sensitivity': [1.0, 1.0], 'daqmx.probe_offset': [0.0, 0.0], 'daqmx.probe_range_v': 10.0,
         'daqmx.encoder_counter': '', 'daqmx.encoder_pulses': 1024, 'daqmx.pressure_channels': [''] * 5,
         'daqmx.pressure_scale': [1.0] * 5, 'daqmx.pressure_offset': [0.0] * 5, 'daqmx.pressure_gauge': True,
         'ambient_pressure': 101325.0, 'daqmx.buffer_s': 2.0}
    with pytest.raises(DaqConfigError, match='probe_channels needs 2'):
        DaqConfig.from_params(p)
    p['daqmx.probe_channels'] = ['Dev1/ai0', 'Dev1/ai1']
    p['daqmx.probe_sensitivity'] = [0.0, 1.0]
    with pytest.raises(DaqConfigError, match='non-zero'):
        DaqConfig.from_params(p)


def test_actuator_outputs_are_clamped_twice_and_safe_on_close():
    dev = FakeDevice()
    drv = DaqmxDriver(['Dev1/ao0', 'Dev1/ao1', 'Dev1/ao2', 'Dev1/ao3'], 0.0, 10.0, 0.0, dev.module())
    assert dev.ao_limits['Dev1/ao0'] == (0.0, 10.0)                       # the channel's own limits
    assert dev.ao_writes[-1] == [0.0] * 4                                 # safe at start
    drv.write([5.0, 12.0, -3.0, float('nan')])
    assert dev.ao_writes[-1] == [5.0, 10.0, 0.0, 0.0] and drv.clamped == 1
    drv.close()
    assert dev.ao_writes[-1] == [0.0] * 4 and not dev.tasks
    with pytest.raises(ValueError, match='4 analog outputs'):
        DaqmxDriver(['Dev1/ao0'], 0.0, 10.0, 0.0, FakeDevice().module())


def test_real_nidaqmx_without_the_driver_fails_cleanly():
    """The real module (installed from PyPI) on a machine without NI-DAQmx: one clear error."""
    import nidaqmx  # pinned in requirements.txt (and in test-py312)

    from hgb_sensors.daqmx import DaqmxSource
    p = {'daqmx.device': 'Dev1', 'sample_rate': FS, 'block_size': N, 'daqmx.probe_channels': ['Dev1/ai0', 'Dev1/ai1'],
         'daqmx.probe_sensitivity': [7874.0, 7874.0], 'daqmx.probe_offset': [-10.0, -10.0],
         'daqmx.probe_range_v': 24.0, 'daqmx.encoder_counter': 'Dev1/ctr0', 'daqmx.encoder_pulses': 1024,
         'daqmx.pressure_channels': [''] * 5, 'daqmx.pressure_scale': [1e5] * 5, 'daqmx.pressure_offset': [0.0] * 5,
         'daqmx.pressure_gauge': True, 'ambient_pressure': 101325.0, 'daqmx.buffer_s': 2.0}
    try:
        DaqmxSource(p)
    except nidaqmx.errors.DaqNotFoundError as exc:
        assert 'NI-DAQmx' in str(exc) and '\n' not in str(exc).strip()
    else:
        pytest.fail('a DAQ opened on a machine without NI-DAQmx')


def test_rig_yaml_opens_every_channel_on_the_reference_device():
    """src/hgb_bringup/config/rig.yaml on the simulated device of src/hgb_bringup/config/rig_daq.nce (the
    reference PCIe-6363): every analog input, the counter on the AI clock and the four
    analog outputs open with their ranges, as NI-DAQmx would check them; the former
    +-24 V probe range is refused by the same check."""
    import configparser
    from dataclasses import replace

    import yaml
    from paths import ROOT

    from hgb_injection.injection_node import PARAMS as INJ_PARAMS
    from hgb_sensors.daqmx import DaqmxSource
    from hgb_sensors.sensor_node import PARAMS
    nce = configparser.ConfigParser()
    nce.read(ROOT / 'src' / 'hgb_bringup' / 'config' / 'rig_daq.nce')
    (section,) = [s for s in nce.sections() if s.startswith('DAQmxDevice ')]
    name, product = section.split(' ', 1)[1], nce[section]['ProductType']
    assert nce[section]['DevIsSimulated'] == '1'
    rig = yaml.safe_load((ROOT / 'src' / 'hgb_bringup' / 'config' / 'rig.yaml').read_text())
    p = {q.name: q.default for q in PARAMS} | rig['sensor_node']['ros__parameters']
    assert p['backend'] == 'daqmx' and p['daqmx.device'] == name
    dev = FakeDevice(product=product, name=name)
    src = DaqmxSource(p, module=dev.module())
    ai = next(t for t in dev.tasks if t.ai)
    wired = [c for c in p['daqmx.pressure_channels'] if c]
    assert ai.ai == [*p['daqmx.probe_channels'], *wired]
    assert next(t for t in dev.tasks if t.ci).clock_source == f'/{name}/ai/SampleClock'
    src.close()
    q = {k.name: k.default for k in INJ_PARAMS} | rig['injection_node']['ros__parameters']
    drv = DaqmxDriver(q['daqmx.ao_channels'], q['daqmx.min_voltage'], q['daqmx.max_voltage'], q['safe_voltage'],
                      module=dev.module())
    assert dev.ao_writes[-1] == [q['safe_voltage']] * 4
    drv.close()
    # the check can fail: the probes straight into the inputs (+-24 V) are refused
    from fake_nidaqmx import DaqError
    with pytest.raises(DaqError, match='not supported'):
        DaqAcquisition(replace(DaqConfig.from_params(p), probe_range_v=24.0), FakeDevice(product=product).module()).start()
    with pytest.raises(DaqError, match='does not exist'):
        DaqAcquisition(replace(DaqConfig.from_params(p), probe_channels=('Dev1/ai0', 'Dev1/ai40')),
                       FakeDevice(product=product).module()).start()
