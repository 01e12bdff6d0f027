"""Crash-lab test data benchmark (figures, not a test), measured on this machine:

- reading a 20-channel, 10 kHz, 2 s ISO-MME test (20 x 20001 = 400k samples), as a folder
  and zipped, and the same with NOVALUE samples (the per-line path);
- CFC 60 filtering all 20 channels;
- the whole chain of `load_test` (read, map 7 channels, convert, filter, t0, resample to 1 ms).
Run:  .venv/bin/python benchmarks/bench_lab.py
"""
from __future__ import annotations

import shutil
import statistics
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

import sheetsim
from sheetsim.compare import load_test
from sheetsim.lab import cfc_filter, read_isomme
from sheetsim.lab.synthetic import lab_channels
from sheetsim.lab.write import ChannelData, write_isomme
from sheetsim.params import load_params

REPEAT = 5


def timed(fn, repeat=REPEAT):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), out


def make_test(folder: Path, novalue: bool = False) -> Path:
    ps = load_params("convertible").with_values(t_end=2.0)
    frame = sheetsim.simulate(ps)
    channels = lab_channels(frame, t0=0.05, t_first=-0.1, t_last=1.9, dt=1e-4, seed=1)      # 7 sensors + switch
    rng = np.random.default_rng(2)
    n = channels[0].values.size
    for k in range(20 - len(channels)):                      # more accelerometers, unmapped
        values = rng.normal(0, 0.5, n)
        channels.append(ChannelData(f"1{k % 10}SEATFR0000AC{'XYZ'[k % 3]}0", f"Accelerometer {k}", "g", values,
                                    1e-4, -0.1))
    if novalue:
        for ch in channels:
            ch.values[::1000] = np.nan
    write_isomme(folder, "BENCH", channels)
    return folder


def main():
    tmp = Path(tempfile.mkdtemp(prefix="bench_lab_"))
    try:
        folder = make_test(tmp / "BENCH")
        size = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())
        archive = tmp / "BENCH.zip"
        with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
            for p in sorted(folder.rglob("*")):
                if p.is_file():
                    z.write(p, p.relative_to(tmp).as_posix())
        holes = make_test(tmp / "HOLES", novalue=True)
        test = read_isomme(folder)
        samples = sum(c.n_samples for c in test.channels)
        print(f"test: {len(test.channels)} channels x {test.channels[0].n_samples} samples = {samples} samples "
              f"at 10 kHz ({size / 1e6:.1f} MB as text, {archive.stat().st_size / 1e6:.1f} MB zipped)")
        best, med, _ = timed(lambda: read_isomme(folder))
        print(f"read the folder                   {best * 1000:7.1f} ms best, {med * 1000:7.1f} ms median "
              f"({samples / best / 1e6:.1f} M samples/s)")
        best, med, _ = timed(lambda: read_isomme(archive))
        print(f"read the zip                      {best * 1000:7.1f} ms best, {med * 1000:7.1f} ms median")
        best, med, _ = timed(lambda: read_isomme(holes))
        print(f"read with NOVALUE samples         {best * 1000:7.1f} ms best, {med * 1000:7.1f} ms median "
              "(NOVALUE read as missing)")
        best, med, _ = timed(lambda: [cfc_filter(c.values, c.dt, 60) for c in test.channels])
        print(f"CFC 60 filter all 20 channels     {best * 1000:7.1f} ms best, {med * 1000:7.1f} ms median "
              f"({samples / best / 1e6:.1f} M samples/s)")
        ps = load_params("convertible")
        best, med, frame = timed(lambda: load_test(folder, ps, cfc=60, t0_from="10ZERO000000EV00:2.5"))
        print(f"load_test (read 20, map 7, CFC 60, t0 from the switch, resample to 1 ms)"
              f"  {best * 1000:7.1f} ms best, {med * 1000:7.1f} ms median -> {len(frame)} rows x "
              f"{frame.shape[1] - 1} columns")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
