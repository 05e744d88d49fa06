"""The probe stream's cost under DDS-Security, estimated: the governance
(ros2_ws/security/governance.xml) encrypts each topic's data (data_protection_kind
ENCRYPT) and signs every RTPS message (rtps_protection_kind SIGN); Fast DDS's
builtin plugin does both with AES-GCM / AES-GMAC, 256-bit keys by default.  The PyPI
Fast DDS has no security plugins, so the cipher is timed here with the
``cryptography`` package (OpenSSL, AES-NI where the CPU has it) on messages of the
probe stream's real size (a PointCloud2 block serialised as CDR), per message:
encrypt + GMAC at the publisher, verify + decrypt at each subscriber.

    python benchmarks/bench_dds_security.py [--seconds 2] [--json]

``cryptography`` goes into the benchmark's own venv (benchmarks/.venv-crypto), never
into the project's.
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from peers import peer_venv  # noqa: E402  (benchmarks/peers.py)

HERE = Path(__file__).resolve().parent
VENV = HERE / '.venv-crypto'
CRYPTO_PIN = 'cryptography==50.0.2'
#: (probe rate Hz, samples per block): the default and the highest rate of docs/interfaces.md
STREAMS = ((10000.0, 200), (20000.0, 400))


def message_bytes(fs: float, block: int) -> int:
    """A probe block as it goes on the wire: the CDR serialisation of its PointCloud2."""
    import numpy as np
    from rosbags.typesys import Stores, get_typestore

    from hgb_core.probe_codec import ProbeBlock, encode_probe, rosbags_types
    store = get_typestore(Stores.ROS2_JAZZY)
    b = ProbeBlock(stamp_ns=0, fs=fs, first_index=0, x=np.zeros(block), y=np.zeros(block), angle=np.zeros(block))
    return len(store.serialize_cdr(encode_probe(b, rosbags_types(store)), 'sensor_msgs/msg/PointCloud2'))


def timed(size: int, seconds: float) -> dict:
    """In the crypto venv: per-message seconds of publisher and subscriber work at this size."""
    from cryptography.hazmat.primitives.ciphers.aead import AESGCM
    key, mac_key = AESGCM.generate_key(256), AESGCM.generate_key(256)
    enc, mac = AESGCM(key), AESGCM(mac_key)
    payload = os.urandom(size)
    nonce = os.urandom(12)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        c = enc.encrypt(nonce, payload, None)               # data_protection_kind ENCRYPT: AES-256-GCM
        tag = mac.encrypt(nonce, b'', c)                    # rtps_protection_kind SIGN: AES-GMAC over the message
        n += 1
    pub = (time.perf_counter() - t0) / n
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        mac.decrypt(nonce, tag, c)
        enc.decrypt(nonce, c, None)
        n += 1
    sub = (time.perf_counter() - t0) / n
    return {'publisher_s': pub, 'subscriber_s': sub}


def venv_python() -> Path:
    return peer_venv(VENV, [CRYPTO_PIN])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=2.0)
    ap.add_argument('--json', action='store_true')
    ap.add_argument('--inner', type=int, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.inner is not None:                                  # in the crypto venv
        print(json.dumps(timed(a.inner, a.seconds)))
        return 0
    py = venv_python()
    ver = subprocess.run([str(py), '-c', 'import cryptography, ssl; print(cryptography.__version__)'],
                         capture_output=True, text=True, check=True).stdout.strip()
    out = {'cipher': 'AES-256-GCM (data) + AES-256-GMAC (RTPS message), cryptography ' + ver, 'streams': []}
    for fs, block in STREAMS:
        size = message_bytes(fs, block)
        r = json.loads(subprocess.run([str(py), __file__, '--inner', str(size), '--seconds', str(a.seconds)],
                                      capture_output=True, text=True, check=True).stdout)
        rate = fs / block
        s = {'sample_rate_hz': fs, 'block_size': block, 'message_bytes': size, 'messages_per_s': rate,
             'publisher_us_per_message': r['publisher_s'] * 1e6, 'subscriber_us_per_message': r['subscriber_s'] * 1e6,
             'publisher_core_share': r['publisher_s'] * rate, 'subscriber_core_share': r['subscriber_s'] * rate,
             'throughput_mb_per_s': size / r['publisher_s'] / 1e6}
        out['streams'].append(s)
        if not a.json:
            print(f'{fs / 1e3:.0f} kHz, {block} samples/block: {size} B x {rate:.0f}/s; publisher '
                  f'{s["publisher_us_per_message"]:.1f} us/message ({100 * s["publisher_core_share"]:.3f} % of a core), '
                  f'each subscriber {s["subscriber_us_per_message"]:.1f} us ({100 * s["subscriber_core_share"]:.3f} %); '
                  f'cipher at {s["throughput_mb_per_s"]:.0f} MB/s', flush=True)
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        print(out['cipher'])
    return 0


if __name__ == '__main__':
    sys.exit(main())
