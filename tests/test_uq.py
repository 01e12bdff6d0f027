"""Uncertain inputs, sampling, propagation, executors and resume."""
from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import sheetsim
from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.studies import executors
from sheetsim.studies.executors import run_variants
from sheetsim.studies.uncertain import load_uncertain, sample
from sheetsim.studies.uq import run_uq

U_TEXT = """[uncertain]
I_pitch = { pct = 15, source = "the paper's corridor" }
mass = { dist = "normal", mean = 1300, sd = 20, low = 1250 }
h_cg = { dist = "triangular", low = 0.21, mode = 0.23, high = 0.26 }
c_t_f = { dist = "uniform", low = 5000, high = 12000 }
k_t_f = { dist = "lognormal", median = 2e6, sigma = 0.3 }
"""


@pytest.fixture
def short():
    return sheetsim.load_params("convertible", sets={"t_end": 1.2})


def _u(tmp_path, text=U_TEXT):
    path = tmp_path / "U.toml"
    path.write_text(text)
    return path


def test_samples_follow_the_declared_marginals_and_repeat_with_the_seed(tmp_path, short):
    entries = load_uncertain(_u(tmp_path), short)
    rows = sample(entries, 1024, "sobol", seed=7)
    assert rows == sample(entries, 1024, "sobol", seed=7)
    assert rows != sample(entries, 1024, "sobol", seed=8)
    x = pd.DataFrame(rows)
    assert x.I_pitch.min() >= 2150 * 0.85 and x.I_pitch.max() <= 2150 * 1.15
    assert abs(x.I_pitch.mean() - 2150) < 2150 * 0.005                   # pct centres on the base value
    for e in entries:
        assert stats.kstest(x[e.name], e.marginal.scipy().cdf).pvalue > 0.01, e.name
    assert x.mass.min() >= 1250                                           # truncated
    for method in ("lhs", "random"):
        y = pd.DataFrame(sample(entries, 500, method, seed=1))
        assert stats.kstest(y.c_t_f, stats.uniform(5000, 7000).cdf).pvalue > 0.01


@pytest.mark.parametrize("text, message", [
    ("[uncertain]\nI_ptch = { pct = 10 }\n", r"unknown parameter 'I_ptch'; did you mean I_pitch\? \(.*U.toml:2\)"),
    ("[uncertain]\nc_t_f = { dist = \"uniform\", low = 9, high = 3 }\n", r"c_t_f \(.*U.toml:2\): low = 9 must be below"),
    ("[uncertain]\nk_s_f = { dist = \"normal\", mean = 20000, sd = 9000 }\n",
     r"k_s_f \(.*U.toml:2\): this normal spread reaches .* must be > 0 .*truncate it with low"),
    ("[uncertain]\nmass = { dist = \"uniform\", low = -5, high = 10 }\n", r"mass \(.*U.toml:2\): this uniform spread"),
    ("[uncertain]\nmass = { dist = \"beta\", a = 1 }\n", r"dist = 'beta', expected one of uniform"),
    ("[uncertain]\nmass = { dist = \"normal\", mean = 1300 }\n", r"a normal spread takes mean, sd, low, high; missing sd"),
    ("[uncertain]\nslide_on = { pct = 10 }\n", r"slide_on .*a switch is not a continuous parameter"),
    ("[uncertain]\nramp_offset_y = { pct = 10 }\n", r"the base value is 0"),
    ("[other]\n", r"expected an \[uncertain\] section"),
])
def test_bad_uncertain_files_name_file_line_and_parameter(tmp_path, short, text, message, capsys):
    path = _u(tmp_path, text)
    with pytest.raises(SheetsimError, match=message):
        load_uncertain(path, short)
    assert main(["uq", "--uncertain", str(path), "--samples", "8", "--workers", "1"]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_a_sobol_sample_needs_a_power_of_two(tmp_path, short, capsys):
    assert main(["uq", "--uncertain", str(_u(tmp_path)), "--samples", "100", "--workers", "1"]) == 2
    assert "a Sobol sample needs a power of 2 (e.g. 64 or 128)" in capsys.readouterr().err


def test_uq_statistics_equal_the_single_runs_and_refusals_are_counted(tmp_path, short, monkeypatch):
    # k_e_f above ~1.4e8 N/m is beyond the explicit stability limit at 1 ms: refused, counted
    text = U_TEXT + 'k_e_f = { dist = "uniform", low = 5e4, high = 3e8 }\n'
    entries = load_uncertain(_u(tmp_path, text), short)
    result = run_uq(short, entries, 32, seed=3, band_samples=8, workers=1, progress=False)
    rows = sample(entries, 32, "sobol", seed=3)
    refused = result.results.refused.to_numpy()
    assert 0 < refused.sum() < 32 and result.to_json()["refused"] == refused.sum()
    assert all("beyond explicit stability" in r for r in result.results.refused_reason[refused == 1])
    rolls, frames = [], []
    for row, bad in zip(rows, refused):
        if not bad:
            frames.append(sheetsim.simulate(short.with_values(**row)))
            rolls.append(sheetsim.summarize(frames[-1])["roll_at_contact_deg"])
    rolls = np.array([r for r in rolls if r is not None])
    s = result.stats["roll_at_contact_deg"]
    assert s["n"] == rolls.size and s["mean"] == pytest.approx(rolls.mean(), rel=1e-12)
    assert s["p95"] == pytest.approx(np.percentile(rolls, 95), rel=1e-12)
    assert list(result.bands.columns[:6]) == ["t", "roll_deg_p5", "roll_deg_p25", "roll_deg_p50", "roll_deg_p75",
                                              "roll_deg_p95"]
    # the bands at every row: numpy's percentiles of the first 8 accepted runs, each while its
    # model applies (model_valid), from the single runs above
    bands = result.bands
    assert result.meta["band_samples"] == 8 and len(bands) == len(frames[0])
    valid = np.stack([f["model_valid"].to_numpy() for f in frames[:8]]) > 0
    assert 0 < valid.all(axis=0).sum() < len(bands)               # some runs stop applying before t_end
    live = valid.any(axis=0)
    for ch in ("roll_deg", "pitch_deg", "roll_rate_deg"):
        stack = np.stack([f[ch].to_numpy() for f in frames[:8]])
        want = np.array([np.percentile(col[ok], [5, 25, 50, 75, 95]) for col, ok in zip(stack.T[live], valid.T[live])])
        got = bands[[f"{ch}_p{p}" for p in (5, 25, 50, 75, 95)]].to_numpy()
        assert np.allclose(got[live], want, rtol=1e-12, atol=1e-12), ch
        assert np.isnan(got[~live]).all()                          # past every run's contact: no band
    # the band runs are made while the study runs, from the first samples and a margin for
    # refusals; with no margin the accepted samples beyond them are run after: the same bands,
    # on 2 workers too
    import sheetsim.studies.uq as uq_module

    monkeypatch.setattr(uq_module, "BAND_MARGIN", 0)
    again = run_uq(short, entries, 32, seed=3, band_samples=8, workers=2, progress=False)
    assert (refused[:8] == 1).any()                                 # so some band runs came after
    pd.testing.assert_frame_equal(again.bands, bands, check_exact=True)


def test_two_workers_and_a_dask_cluster_equal_one_process(short):
    from dask.distributed import Client, LocalCluster

    rows = [{"I_pitch": 1800.0 + 20 * i, "speed_kmh": 70 + 0.3 * i} for i in range(24)]
    one = run_variants(short, rows, workers=1, chunk=5, progress=False)
    two = run_variants(short, rows, workers=2, chunk=5, progress=False)
    pd.testing.assert_frame_equal(one, two, check_exact=True)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      host="127.0.0.1") as cluster, Client(cluster) as client:
        dask = run_variants(short, rows, executor=client, chunk=5, progress=False)
    pd.testing.assert_frame_equal(one, dask, check_exact=True)
    assert one["roll_at_contact_deg"].nunique() == 24


def test_a_study_runs_its_last_chunks_here_while_its_dask_client_connects(short, monkeypatch):
    # the CLI's client is made in a thread (dask_connecting): until it is there this process
    # runs chunks from the end; the rest go to the cluster; the same bits as one process
    from concurrent.futures import Future

    from dask.distributed import Client, LocalCluster

    rows = [{"I_pitch": 1800.0 + 20 * i, "speed_kmh": 70 + 0.3 * i} for i in range(24)]
    one = run_variants(short, rows, workers=1, chunk=5, progress=False)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      host="127.0.0.1") as cluster, Client(cluster) as client:
        pending, ran, kept = Future(), [], []
        arrays, finish = executors.summary_arrays, executors._finish

        def run(base, rows, first_index, **kw):  # here (the cluster's workers run the real one):
            ran.append(first_index // 5)          # the client comes once 2 chunks have run
            if len(ran) == 2:
                pending.set_result(client)
            return arrays(base, rows, first_index=first_index, **kw)

        def keep(store, i, table, bar):
            kept.append(i)
            return finish(store, i, table, bar)
        monkeypatch.setattr(executors, "summary_arrays", run)
        monkeypatch.setattr(executors, "_finish", keep)
        late = run_variants(short, rows, executor=pending, chunk=5, progress=False)
    pd.testing.assert_frame_equal(one, late, check_exact=True)
    assert ran == [4, 3]                                    # the last two here, then the cluster's
    # kept once the cluster has the rest: saving is Python, against the connecting import's lock
    assert kept[:2] == [3, 4] and sorted(kept) == [0, 1, 2, 3, 4]
    failed = Future()
    failed.set_exception(SheetsimError("--scheduler tcp://x:1: cannot reach the Dask scheduler"))
    with pytest.raises(SheetsimError, match="cannot reach"):
        run_variants(short, rows, executor=failed, chunk=5, progress=False)


def test_the_dask_connection_begins_at_the_study_s_first_look_and_once(monkeypatch):
    # begun with the command, the import's Python had slowed the sampling fivefold
    import time

    calls = []

    def client(address):
        calls.append(address)
        if address.endswith(":2"):
            raise SheetsimError(f"--scheduler {address}: cannot reach the Dask scheduler")
        return "the client"
    monkeypatch.setattr(executors, "dask_client", client)
    pending = executors.dask_connecting("tcp://127.0.0.1:1")
    time.sleep(0.1)
    assert calls == []                                      # nothing until the study looks
    assert pending.result(timeout=10) == "the client" and pending.done()
    assert calls == ["tcp://127.0.0.1:1"]
    failing = executors.dask_connecting("tcp://127.0.0.1:2")
    while not failing.done():
        time.sleep(0.01)
    with pytest.raises(SheetsimError, match="cannot reach"):
        failing.result()
    assert calls == ["tcp://127.0.0.1:1", "tcp://127.0.0.1:2"]


def test_an_interrupted_study_resumes_without_redoing_finished_chunks(tmp_path, short, monkeypatch):
    rows = [{"I_pitch": 1800.0 + 15 * i} for i in range(20)]
    whole = run_variants(short, rows, workers=1, chunk=4, progress=False)
    parts = tmp_path / "res.csv.parts"
    real, calls = executors._chunk_task, []

    def stopping(base, chunk_rows, first, *rest):
        calls.append(first)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(base, chunk_rows, first, *rest)

    monkeypatch.setattr(executors, "_chunk_task", stopping)
    with pytest.raises(SheetsimError, match=r"interrupted; 2 of 5 chunks kept in .*rerun the same command with --resume"):
        run_variants(short, rows, workers=1, chunk=4, parts=parts, progress=False)
    assert sorted(p.name for p in parts.glob("chunk_*.npz")) == ["chunk_000000.npz", "chunk_000001.npz"]
    with pytest.raises(SheetsimError, match="--resume to continue it, or --force"):
        run_variants(short, rows, workers=1, chunk=4, parts=parts, progress=False)
    calls.clear()
    monkeypatch.setattr(executors, "_chunk_task", lambda *a: calls.append(a[2]) or real(*a))
    resumed = run_variants(short, rows, workers=1, chunk=4, parts=parts, resume=True, progress=False)
    assert calls == [8, 12, 16]                                  # only the unfinished chunks ran
    pd.testing.assert_frame_equal(whole, resumed, check_exact=True)
    with pytest.raises(SheetsimError, match="holds chunks of another study"):
        run_variants(short, rows[:-1], workers=1, chunk=4, parts=parts, resume=True, progress=False)


def test_uq_command_resumes_an_interrupted_study_with_two_workers(tmp_path, capsys, monkeypatch):
    """Interrupted in this process after two chunks, resumed by the command with 2 worker
    processes: the kept chunks are not redone (their files untouched) and the results equal an
    uninterrupted run's."""
    u = _u(tmp_path, "[uncertain]\nI_pitch = { pct = 15 }\nh_cg = { pct = 10 }\n")
    base = ["uq", "--set", "t_end=0.5", "--uncertain", str(u), "--samples", "8", "--chunk", "2",
            "--band-samples", "0", "--json"]
    assert main(base + ["--workers", "1", "-o", str(tmp_path / "whole.csv")]) == 0
    whole = json.loads(capsys.readouterr().out)
    real, calls = executors._chunk_task, []

    def stopping(*args):
        calls.append(args[2])
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(executors, "_chunk_task", stopping)
    out = tmp_path / "res.csv"
    assert main(base + ["--workers", "1", "-o", str(out)]) == 130          # an interrupt's exit code
    err = capsys.readouterr().err
    assert "interrupted; 2 of 4 chunks kept in" in err and "with --resume" in err and err.count("\n") == 1
    parts = tmp_path / "res.csv.parts"
    kept = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in parts.glob("chunk_*.npz")}
    assert sorted(kept) == ["chunk_000000.npz", "chunk_000001.npz"]
    monkeypatch.setattr(executors, "_chunk_task", real)
    seen = {}
    monkeypatch.setattr(shutil, "rmtree", lambda path, **kw: seen.setdefault("kept", {
        p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in Path(path).glob("chunk_*.npz")}))
    assert main(base + ["--workers", "2", "-o", str(out), "--resume"]) == 0
    assert json.loads(capsys.readouterr().out) == whole
    assert len(seen["kept"]) == 4 and all(seen["kept"][name] == kept[name] for name in kept)   # not redone
    pd.testing.assert_frame_equal(pd.read_csv(out), pd.read_csv(tmp_path / "whole.csv"), check_exact=True)


def test_uq_command_writes_results_json_plot_and_workbook(tmp_path, capsys):
    u = tmp_path / "U.toml"
    assert main(["uq", "--init", "-o", str(u), "--vehicle", "midsize"]) == 0
    text = u.read_text()
    assert "I_pitch = { pct = 15" in text and "k_t_f = { pct = 30" in text and "ramp_offset_y" in text
    assert "speed_kmh" not in text                           # the paper's value is no estimate
    load_uncertain(u, sheetsim.load_params("midsize"))       # the written file reads back
    out = tmp_path / "res.csv"
    capsys.readouterr()
    args = ["uq", "--vehicle", "midsize", "--set", "t_end=1.2", "--uncertain", str(u), "--samples", "16",
            "--workers", "1", "--band-samples", "4", "-o", str(out), "--json", "--plot", str(tmp_path / "u.png"),
            "--workbook", str(tmp_path / "b.xlsx")]
    assert main(args) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["samples"] == 16 and got["refused"] == 0
    assert set(got["outputs"]["roll_at_contact_deg"]) == {"mean", "sd", "p5", "p50", "p95", "n"}
    table = pd.read_csv(out)
    assert list(table.columns[:3]) == ["sample", "refused", "refused_reason"] and len(table) == 16
    assert table.roll_at_contact_deg.mean() == pytest.approx(got["outputs"]["roll_at_contact_deg"]["mean"])
    meta = json.loads((tmp_path / "res.meta.json").read_text())
    assert meta["samples"] == 16 and meta["vehicle"] == "midsize" and "I_pitch" in meta["uncertain"]
    assert len(pd.read_csv(tmp_path / "res.bands.csv")) == 1201
    from openpyxl import load_workbook

    assert "Bands" in load_workbook(tmp_path / "b.xlsx").sheetnames
    assert not (tmp_path / "res.csv.parts").exists()          # finished: nothing left to resume
    assert main(args) == 2                                    # the outputs exist: --force needed
    assert "exists; use --force" in capsys.readouterr().err


def test_speed_for_roll_spread_brackets_the_nominal_answer(tmp_path):
    from sheetsim.studies.uq import speed_for_roll_spread

    ps = sheetsim.load_params("convertible", sets={"t_end": 2.5})
    entries = load_uncertain(_u(tmp_path, "[uncertain]\nI_pitch = { pct = 15 }\nh_cg = { pct = 10 }\n"), ps)
    spread = speed_for_roll_spread(ps, entries, 8, 180.0)
    nominal = sheetsim.studies.speed_for_roll(ps, 180.0).speed_kmh
    s = spread["speed_kmh"]
    assert spread["out_of_reach"] == 0 and s["n"] == 8
    assert s["p5"] - 1 < nominal < s["p95"] + 1
    # each sample's speed found on its own by speed_for_roll (single runs), to the roots' 1e-3 km/h
    each = np.array([sheetsim.studies.speed_for_roll(ps.with_values(**row), 180.0).speed_kmh
                     for row in sample(entries, 8, "sobol", 0)])
    assert each.std(ddof=1) > 0.1
    for key, want in (("mean", each.mean()), ("sd", each.std(ddof=1)), ("p5", np.percentile(each, 5)),
                      ("p50", np.percentile(each, 50)), ("p95", np.percentile(each, 95))):
        assert s[key] == pytest.approx(want, abs=2e-3), key


def test_uq_command_gives_the_same_results_on_one_two_workers_and_a_scheduler(tmp_path, capsys):
    from dask.distributed import LocalCluster

    u = _u(tmp_path, "[uncertain]\nI_pitch = { pct = 15 }\nh_cg = { pct = 10 }\n")
    base = ["uq", "--set", "t_end=1.2", "--uncertain", str(u), "--samples", "16", "--chunk", "5",
            "--band-samples", "0", "--json"]
    outs = []
    assert main(base + ["--workers", "1"]) == 0
    outs.append(json.loads(capsys.readouterr().out))
    assert main(base + ["--workers", "2"]) == 0
    outs.append(json.loads(capsys.readouterr().out))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      host="127.0.0.1") as cluster:
        assert main(base + ["--scheduler", cluster.scheduler_address]) == 0
        outs.append(json.loads(capsys.readouterr().out))
    assert outs[0] == outs[1] == outs[2] and outs[0]["samples"] == 16
    assert main(base + ["--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err


def test_band_percentiles_are_numpys_to_the_bit():
    """The bands' percentiles in one pass over the columns equal np.nanpercentile's (the
    linear method) bit for bit, with NaN anywhere (a run that has left the model) and in
    whole columns."""
    import warnings

    from sheetsim.studies.uq import nan_percentiles

    rng = np.random.default_rng(1)
    for trial in range(30):
        x = rng.normal(size=(int(rng.integers(1, 300)), 200)) * 10.0 ** rng.integers(-3, 4)
        x[rng.random(x.shape) < rng.random()] = np.nan
        x[:, :3] = np.nan
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            want = np.nanpercentile(x, [5, 25, 50, 75, 95], axis=0)
        assert nan_percentiles(x, [5, 25, 50, 75, 95]).tobytes() == want.tobytes(), trial


PARENT = os.getpid()
_REAL_TASK = executors._chunk_task


def _slow_in_workers(*args):
    """A chunk task that takes a minute in a worker process and none in this one."""
    if os.getpid() != PARENT:
        time.sleep(60)
    return _REAL_TASK(*args)


def test_a_slow_worker_does_not_hold_the_study_up(short, monkeypatch):
    """On 2 workers this process is one of them: it runs every chunk no worker has taken,
    then those still in the worker's hands (one running, two queued); the study ends
    without waiting for the worker, with the results of one process to the bit."""
    rows = [{"I_pitch": 1800.0 + 20 * i, "speed_kmh": 70 + 0.3 * i} for i in range(24)]
    one = run_variants(short, rows, workers=1, chunk=4, progress=False)
    calls = []
    # the pool pickles the task by name: the module's attribute must be a module-level function
    monkeypatch.setattr(executors, "_chunk_task", _slow_in_workers)
    counted = executors._help

    def helping(futures, todo, run_here, *rest):
        return counted(futures, todo, lambda i: calls.append(i) or run_here(i), *rest)

    monkeypatch.setattr(executors, "_help", helping)
    start = time.monotonic()
    two = run_variants(short, rows, workers=2, chunk=4, progress=False)
    assert time.monotonic() - start < 30
    assert sorted(calls) == list(range(6))         # every chunk ran here, none came from the worker
    pd.testing.assert_frame_equal(one, two, check_exact=True)


def test_no_more_worker_processes_than_chunks_to_share(short, monkeypatch):
    """One chunk runs in this process alone; 3 chunks on 8 workers start 2 (this process is
    the third), with the results of one process."""
    rows = [{"I_pitch": 1800.0 + 20 * i} for i in range(12)]
    one = run_variants(short, rows, workers=1, chunk=4, progress=False)
    started, real = [], executors.ProcessPoolExecutor
    monkeypatch.setattr(executors, "ProcessPoolExecutor",
                        lambda max_workers, **kw: started.append(max_workers) or real(max_workers=max_workers, **kw))
    alone = run_variants(short, rows[:4], workers=2, chunk=4, progress=False)
    assert started == []
    pd.testing.assert_frame_equal(one.iloc[:4], alone, check_exact=True)
    shared = run_variants(short, rows, workers=8, chunk=4, progress=False)
    assert started == [2]
    pd.testing.assert_frame_equal(one, shared, check_exact=True)


def test_the_last_chunks_are_small_and_the_layout_depends_on_the_runs_alone():
    """The default layout: chunk_size(runs) each, then the last 2 x chunk_size runs in
    quarters of it (at least 16), whoever is free taking the next; an explicit chunk is
    even, and keeps the fingerprint form studies were kept in before (one size)."""
    from sheetsim.studies.executors import _fingerprint, chunk_size, chunk_sizes

    assert chunk_sizes(4096) == [256] * 14 + [64] * 8
    assert chunk_sizes(98_304) == [1000] * 96 + [304] + [250] * 8
    assert chunk_sizes(100) == [16] * 6 + [4]
    assert chunk_sizes(10, 4) == [4, 4, 2] and chunk_sizes(0) == [] and chunk_sizes(5) == [5]
    for runs in (1, 15, 16, 17, 63, 64, 65, 129, 1023, 1025, 5000, 16_001, 200_000):
        sizes, size = chunk_sizes(runs), chunk_size(runs)
        assert sum(sizes) == runs and all(s > 0 for s in sizes)
        assert max(sizes) <= size and len(sizes) >= min(16, -(-runs // 64))
        tail, small = min(runs, 2 * size), max(16, size // 4)
        assert all(s <= small for s, end in zip(sizes, np.cumsum(sizes)) if end > runs - tail)
    short = sheetsim.load_params("convertible")
    rows = [{"mass": 1300.0 + i} for i in range(10)]
    assert _fingerprint(short, rows, [4, 4, 2]) != _fingerprint(short, rows, [4, 2, 4])
    import hashlib

    old = json.dumps({"values": short.values, "tables": short.tables, "rows": rows, "chunk": 4}, sort_keys=True,
                     default=float)
    assert _fingerprint(short, rows, [4, 4, 2]) == hashlib.sha256(old.encode()).hexdigest()


def test_a_study_is_cut_into_enough_chunks_to_share():
    """At least 16 chunks where the runs allow (two workers get 8 each, not 3 and 2 of
    1000), none above 1000 runs or below 64, the same for any number of workers."""
    from sheetsim.studies.executors import chunk_size

    assert [chunk_size(n) for n in (10, 1000, 4096, 16000, 98_304)] == [64, 64, 256, 1000, 1000]
    for runs in (1, 63, 64, 65, 1023, 1024, 1025, 5000, 15_999, 16_001, 200_000):
        size = chunk_size(runs)
        tasks = -(-runs // size)
        assert 64 <= size <= 1000 and tasks >= min(16, -(-runs // 64))


def test_a_study_kept_in_csv_chunks_before_resumes(tmp_path, short, monkeypatch):
    """A folder an older sheetsim kept (each chunk a CSV, floats as %.17g) resumes: its
    chunks are read, not run again, and the results are the same to the bit."""
    rows = [{"I_pitch": 1800.0 + 15 * i} for i in range(12)]
    whole = run_variants(short, rows, workers=1, chunk=4, progress=False)
    parts = tmp_path / "old.csv.parts"
    run_variants(short, rows, workers=1, chunk=4, parts=parts, progress=False)
    for i, kept in enumerate(sorted(parts.glob("chunk_*.npz"))[:2]):       # as the older release wrote them
        table = whole.iloc[4 * i:4 * i + 4]
        table.to_csv(kept.with_suffix(".csv"), index=False, float_format="%.17g", na_rep="nan")
    for kept in parts.glob("chunk_*.npz"):
        kept.unlink()
    real, calls = executors._chunk_task, []
    monkeypatch.setattr(executors, "_chunk_task", lambda *a: calls.append(a[2]) or real(*a))
    resumed = run_variants(short, rows, workers=1, chunk=4, parts=parts, resume=True, progress=False)
    assert calls == [8]
    pd.testing.assert_frame_equal(whole, resumed, check_exact=True)


@pytest.mark.parametrize("arrow", [False, True], ids=["repr", "pyarrow"])
def test_the_results_text_made_chunk_by_chunk_is_the_tables_bytes(tmp_path, short, monkeypatch, arrow):
    # the CSV a study writes is made a chunk at a time as they come back (on 2 workers, and
    # with chunks kept and resumed): the same bytes as the results table written whole,
    # refusals' reasons (with their commas, quoted) among them
    from sheetsim import csvtext

    monkeypatch.setattr(csvtext, "HAS_ARROW", arrow)
    monkeypatch.setattr(csvtext, "ARROW_FROM", 1)
    text = U_TEXT + 'k_e_f = { dist = "uniform", low = 5e4, high = 3e8 }\n'
    entries = load_uncertain(_u(tmp_path, text), short)
    result = run_uq(short, entries, 256, seed=3, band_samples=0, workers=2, chunk=40, progress=False,
                    results_csv=True, parts=tmp_path / "parts")
    assert 0 < result.refused < 256 and any("," in r for r in result.results.refused_reason)
    assert result.csv_text == csvtext.table_text(result.results)
    monkeypatch.setattr(csvtext, "HAS_ARROW", False)
    assert result.csv_text == csvtext.table_text(result.results)
    resumed = run_uq(short, entries, 256, seed=3, band_samples=0, workers=1, chunk=40, progress=False,
                     results_csv=True, parts=tmp_path / "parts", resume=True)          # every chunk read back
    assert resumed.csv_text == result.csv_text
    assert pd.read_csv(pd.io.common.StringIO(result.csv_text), keep_default_na=False).shape == (256, 3 + len(entries) + 10)
