"""Where a large study's runs happen: in this process, in it and local worker processes, or
on a Dask cluster; all through the batch kernel, in chunks.

The work is split into chunks (about 1000 variants each, smaller at the end); every chunk is
one call of ``kernel_summaries`` wherever it runs, so results are the same bit for bit
whichever executor ran them, and they come back in sample order.  Finished chunks can be
kept in a folder, so an interrupted study resumes without redoing them.  No scheduler of
our own: ``concurrent.futures`` and ``dask.distributed`` do the scheduling; beside local
workers this process only takes the chunks their pool has not yet handed out (a future it
can still cancel), and at the end the few queued for a worker.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import sys
import threading
from collections import deque
from concurrent.futures import Future, ProcessPoolExecutor
from itertools import accumulate
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..engine import loops_of, n_rows, resolve
from ..engine.kernel import SummaryArrays, summary_arrays
from ..engine.variants import ColumnRows
from ..errors import Interrupted, SheetsimError
from ..outputs import atomic_write
from ..params import ParamSet
from .stopping import Stops, die_with_parent, is_interrupt

if TYPE_CHECKING:
    import pandas as pd

CHUNK = 1000


def run_variants(base: ParamSet, rows: list[dict], *, executor=None, workers: int | None = 1, chunk: int | None = None,
                 parts: Path | None = None, resume: bool = False, progress: bool | None = None,
                 engine: str = "auto", meanwhile=None, kept=None) -> pd.DataFrame:
    """Every variant's summary (``kernel_summaries`` columns), one row per variant in order.

    executor: a ``concurrent.futures.Executor`` or a ``dask.distributed.Client`` (or a future
    of one, ``dask_connecting``: the last chunks run here until it is there); else
    ``workers`` local processes (1: this process).  parts: a folder keeping each finished
    chunk (resume=True takes the ones already there).  chunk: variants a task; None takes
    ``chunk_sizes(len(rows))`` (smaller chunks last, so the workers end together).  Local
    workers: this process and ``workers - 1`` more, this one taking the next chunk no worker
    has taken whenever it is free.  meanwhile: a function called once while the workers run
    (the caller's own work, on this process's core), or before the chunks in this process.
    kept: a function called here with (its first variant's index, its ``SummaryArrays``) as
    each chunk is kept, resumed ones first, in no set order (the caller's own work on each
    chunk, done while the rest run rather than after the last)."""
    if chunk is not None and chunk < 1:
        raise SheetsimError(f"chunk {chunk}: expected at least 1 variant a chunk")
    sizes = chunk_sizes(len(rows), chunk)
    starts = [0, *accumulate(sizes)][:-1]
    chunks = [(start, rows[start:start + size]) for start, size in zip(starts, sizes)]
    store = _Parts(parts, _fingerprint(base, rows, sizes), resume,
                   lambda: _fingerprint(base, list(rows), sizes)) if parts is not None else None
    done = {i: store.load(i) for i in range(len(chunks)) if store and store.has(i)}
    todo = [i for i in range(len(chunks)) if i not in done]
    if kept is not None:
        for i, arrays in done.items():
            kept(starts[i], arrays)
        store = _Kept(store, kept, starts)
    # the kernel keeps these as parameters
    varied = tuple(sorted(rows.names() if isinstance(rows, ColumnRows) else {k for row in rows for k in row}))
    engine = _engine_for(base, len(rows), engine, varied)
    bar = _bar(len(rows), progress, initial=sum(len(chunks[i][1]) for i in done))
    own, stops, futures = None, Stops(), {}
    # chunks run here while a Dask client connects, kept once the cluster has the rest (or on
    # the way out): keeping one is Python (its save, its text), and the connecting thread's
    # import holds the interpreter lock, which a save's every write gave it for 5 ms (a 12 ms
    # save took 0.28 s, the cluster waiting); the kernel's calls hold no lock
    ran = {}

    def run_here(i):
        return _chunk_task(base, chunks[i][1], chunks[i][0], engine, varied)

    def keep_ran():
        for i in sorted(ran):
            done[i] = _finish(store, i, ran.pop(i), bar)

    try:
        with stops:
            if isinstance(executor, Future):      # a Dask client still connecting: the last chunks here meanwhile
                while todo and not executor.done():
                    _stop_if_asked(stops)
                    i = todo.pop()
                    ran[i] = run_here(i)
                executor = executor.result()
            if len(todo) > 1 and executor is None and (workers or 1) > 1:      # one chunk: this process alone
                own = executor = ProcessPoolExecutor(max_workers=min(workers, len(todo)) - 1, initializer=_warm,
                                                      initargs=(base, engine, varied, os.getpid()))
            submit = executor.submit if executor is not None else None
            if todo and executor is not None and hasattr(executor, "scheduler_info"):
                executor.run(_warm, base, engine, varied)   # a Dask client: every worker loads the kernel first
                submit = _dask_submit(executor, base)
            if executor is None:
                if meanwhile is not None:
                    meanwhile()
                for i in todo:
                    _stop_if_asked(stops)
                    done[i] = _finish(store, i, run_here(i), bar)
            else:
                futures = {i: submit(_chunk_task, base, chunks[i][1], chunks[i][0], engine, varied) for i in todo}
                keep_ran()
                if meanwhile is not None:
                    meanwhile()
                if own is not None:
                    _help(futures, todo, run_here, done, store, bar, stops)
                for i in todo:                   # in order: results come back in sample order
                    _stop_if_asked(stops)
                    if i not in done:
                        done[i] = _finish(store, i, futures[i].result(), bar)
    except BaseException as exc:
        keep_ran()
        if not is_interrupt(exc):
            raise
        saved = (f"; {len(done)} of {len(chunks)} chunks kept in {parts}, rerun the same command with --resume to "
                 "continue" if parts is not None else "; nothing kept (give -o RESULTS to keep finished chunks)")
        raise Interrupted(f"interrupted{saved}") from None
    finally:
        if own is not None:
            _end_pool(own, all(f.done() for f in futures.values()))
        if bar is not None:
            bar.close()
    if not chunks:
        raise SheetsimError("the study has no samples")
    return SummaryArrays.joined([done[i] for i in range(len(chunks))]).frame()


def dask_client(address: str | None):
    """A client of the Dask scheduler at ``address`` (or ``DASK_SCHEDULER_ADDRESS``)."""
    address = address or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if not address:
        return None
    try:
        from dask.distributed import Client
    except ImportError:
        raise SheetsimError("--scheduler needs Dask: pip install 'sheetsim[dask]'") from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SheetsimError(f"--scheduler {address}: cannot reach the Dask scheduler ({exc})") from None


def dask_connecting(address: str | None) -> Future | None:
    """``dask_client(address)`` as a future, made in a thread from the first look at it
    (``run_variants``, once the study is sampled and its kernel loaded): it takes the future
    as its executor and runs the study's last chunks in this process until the client is
    there.  Importing dask.distributed takes 0.45 s of Python here: begun with the study, it
    had slowed the sampling and the kernel's loading fivefold and twofold (one interpreter
    lock); begun after them it runs beside this process's runs, which hold no lock.  Dask
    missing is refused at once; an unreachable scheduler when the study first needs it."""
    address = address or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if not address:
        return None
    if importlib.util.find_spec("distributed") is None:
        raise SheetsimError("--scheduler needs Dask: pip install 'sheetsim[dask]'")
    return _Connecting(address)


class _Connecting(Future):
    """A Dask client's future whose connection begins at the first ``done`` or ``result``."""

    def __init__(self, address: str):
        super().__init__()
        self._address, self._begun = address, threading.Lock()

    def _begin(self):
        if self._begun.acquire(blocking=False):        # once: the lock is never released
            threading.Thread(target=self._connect, name="dask-connect", daemon=True).start()

    def _connect(self):
        try:
            self.set_result(dask_client(self._address))
        except BaseException as exc:                    # the study raises it where it waits for the client
            self.set_exception(exc)

    def done(self):
        self._begin()
        return super().done()

    def result(self, timeout=None):
        self._begin()
        return super().result(timeout)


def _dask_submit(client, base: ParamSet):
    """``client.submit`` for a study's chunks: the base sent to every worker once (not with
    each task), no key made by hashing each task's samples (every chunk differs anyway)."""
    shared = client.scatter(base, broadcast=True, hash=False)

    def submit(fn, base_, *args):
        return client.submit(fn, shared, *args, pure=False)
    return submit


def chunk_sizes(runs: int, chunk: int | None = None) -> list[int]:
    """The variants of each chunk, in order: ``chunk`` each when given; else
    ``chunk_size(runs)`` each, the last ``2 * chunk_size`` runs in chunks of a quarter of it
    (at least 16).  Whoever is free takes the next chunk, so the small ones at the end let
    the workers finish within a small chunk of each other (with chunks of 256 one of 2 was
    idle up to a whole chunk, ~45 ms of a 0.5 s study).  It depends on the runs alone, so a
    study resumes with any number of workers."""
    if chunk is not None:
        return [min(chunk, runs - start) for start in range(0, runs, chunk)]
    size = chunk_size(runs)
    tail = min(runs, 2 * size)
    return chunk_sizes(runs - tail, size) + chunk_sizes(tail, max(16, size // 4))


def chunk_size(runs: int) -> int:
    """CHUNK variants a task, or fewer so that a study has at least 16 tasks to share among
    the workers (4096 runs in chunks of 1000 left one of 2 workers a chunk behind: 1.6x, not
    2x); never below 64, a task's own cost then staying under a tenth of its runs'.  It
    depends on the runs alone, so a study resumes with any number of workers."""
    return max(64, min(CHUNK, -(-runs // 16)))


def _chunk_task(base: ParamSet, rows: list[dict], first: int, engine: str, varied=()) -> SummaryArrays:
    """A chunk's summaries as arrays (``kernel_summaries``' numbers, no DataFrame): what a
    worker sends back and the folder keeps, small to pickle and to save."""
    return summary_arrays(base, rows, engine=engine, on_invalid="refuse", first_index=first, varied=varied)


def _help(futures: dict, todo: list[int], run_here, done: dict, store, bar, stops):
    """This process as one more worker: it takes, in order, each chunk no worker has taken
    yet (a future that can still be cancelled) and runs it here, keeping the workers'
    finished chunks as it goes.  The chunks left are then in the workers' hands, each with
    one running and two queued: it runs those too, the last first, rather than wait for
    them (whichever copy ends first is kept; both are the same to the bit)."""
    finished = deque()                    # appended to by the pool's thread as each future ends
    for j in todo:
        futures[j].add_done_callback(lambda _, j=j: finished.append(j))

    def keep_finished():
        while finished:
            j = finished.popleft()
            if j not in done and not futures[j].cancelled():
                done[j] = _finish(store, j, futures[j].result(), bar)

    for i in todo:
        _stop_if_asked(stops)
        keep_finished()
        if i not in done and futures[i].cancel():
            done[i] = _finish(store, i, run_here(i), bar)
    for i in reversed(todo):
        _stop_if_asked(stops)
        keep_finished()
        if i not in done:
            done[i] = _finish(store, i, run_here(i), bar)


def _stop_if_asked(stops):
    if stops.asked:
        raise KeyboardInterrupt


def _end_pool(pool: ProcessPoolExecutor, finished: bool = False):
    """Cancel what has not started and end the workers now (a chunk in hand is dropped: it
    was not kept, or this process ran it too).  ``finished``: every chunk is back, the
    workers are idle and end by themselves (the pool's own thread joins them, not the study)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    results = getattr(pool, "_result_queue", None)          # shutdown drops the pool's name for it
    pool.shutdown(wait=False, cancel_futures=True)
    if finished:
        return
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(5)
    # a worker ended while it sent a result leaves the pool's thread reading the rest for
    # ever (this process holds the pipe's other writing end), and Python's exit hook joins
    # that thread: the process never exits.  With this end closed too the read ends (EOF).
    writer = getattr(results, "_writer", None)
    if writer is not None:
        writer.close()
    # the pool's own thread closes its wake-up pipe as it ends; ended before this process
    # exits, or Python's exit hook may write to the pipe as it closes (EBADF, on stderr)
    thread = getattr(pool, "_executor_manager_thread", None)
    if thread is not None:
        thread.join(5)


def _warm(base: ParamSet, engine: str, varied=(), parent: int | None = None):
    """A worker process loads (or compiles) the kernel once, before its first chunk; a local
    worker ends with its parent (studies.stopping)."""
    if parent is not None:
        die_with_parent(parent)
    loops_of(base, varied=varied).kernel(engine)


def _engine_for(base: ParamSet, runs: int, engine: str, varied=()) -> str:
    """Decide once, here, whether the whole study pays for compiling; compiling it here first
    puts it in the cache, so local workers load it instead of each compiling it."""
    loops = loops_of(base, varied=varied)
    chosen = resolve(engine)
    kernel = loops.kernel(chosen, runs=runs, rows=n_rows(base))
    return "python" if kernel is loops._kernel["python"] else "compiled"


def _finish(store, i, table, bar):
    if store is not None:
        store.save(i, table)
    if bar is not None:
        bar.update(len(table.refused))
    return table


def _bar(total, progress, initial=0):
    if progress is False or (progress is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", file=sys.stderr, leave=False)


def _fingerprint(base: ParamSet, rows, sizes: list[int]) -> str:
    """What the kept chunks belong to: the base values and tables, the samples, the chunking
    (even chunks as their one size, the form studies were kept in before the small last ones).
    Samples as columns: their bits hashed (their JSON took 1.4 s at 32768 samples); as a
    list of dicts, and as an older release kept a study of columns: their JSON."""
    even = len(set(sizes[:-1])) <= 1 and (not sizes or sizes[-1] <= sizes[0])
    chunk = (sizes[0] if sizes else 0) if even else sizes
    samples = {"samples": rows.digest()} if isinstance(rows, ColumnRows) else {"rows": rows}
    text = json.dumps({"values": base.values, "tables": base.tables, **samples, "chunk": chunk}, sort_keys=True,
                      default=float)
    return hashlib.sha256(text.encode()).hexdigest()


class _Kept:
    """A study's store (or none) that also hands each chunk it keeps to the caller's ``kept``."""

    def __init__(self, store, kept, starts):
        self.store, self.kept, self.starts = store, kept, starts

    def save(self, i: int, chunk: SummaryArrays):
        if self.store is not None:
            self.store.save(i, chunk)
        self.kept(self.starts[i], chunk)


class _Parts:
    """Finished chunks on disk beside a manifest naming the study they belong to: one
    ``chunk_NNNNNN.npz`` each (numpy's zip, each array with its CRC-32, checked as it is
    read), written to a temporary name and renamed, so a chunk is there whole or not at all
    whenever the study is killed.  Saving a chunk costs about a millisecond (its CSV, as
    before, 40 ms: 1.6 s of a 32768-sample study).  A folder of an older study, its chunks
    as ``chunk_NNNNNN.csv`` (floats written exactly), still resumes: those are read as CSV."""

    def __init__(self, folder: Path, fingerprint: str, resume: bool, older=None):
        self.folder = Path(folder)
        manifest = self.folder / "manifest.json"
        if self.folder.exists() and any(self.folder.iterdir()):
            if not resume:
                raise SheetsimError(f"{self.folder} holds chunks of an earlier run (interrupted?): --resume to "
                                    "continue it, or --force to start over")
            try:
                kept = json.loads(manifest.read_text())["fingerprint"]
            except (OSError, ValueError, KeyError):
                raise SheetsimError(f"{manifest}: missing or unreadable; not a sheetsim study folder") from None
            if kept != fingerprint and (older is None or kept != older()):     # older: the JSON form
                raise SheetsimError(f"{self.folder} holds chunks of another study (other samples, base or chunk "
                                    "size); --force to start over")
            for tmp in self.folder.glob(".*.tmp"):       # a chunk being written when the study was killed
                tmp.unlink()
        self.folder.mkdir(parents=True, exist_ok=True)
        manifest.write_text(json.dumps({"fingerprint": fingerprint}) + "\n")

    def _path(self, i: int, suffix: str = ".npz") -> Path:
        return self.folder / f"chunk_{i:06d}{suffix}"

    def has(self, i: int) -> bool:
        return self._path(i).is_file() or self._path(i, ".csv").is_file()

    def load(self, i: int) -> SummaryArrays:
        if not self._path(i).is_file():
            return self._load_csv(i)
        try:
            with np.load(self._path(i), allow_pickle=False) as kept:
                return SummaryArrays(tuple(kept["keys"].tolist()), kept["values"], kept["refused"],
                                     kept["reasons"].tolist())
        except (OSError, ValueError, KeyError) as exc:       # zipfile's BadZipFile is an OSError
            raise SheetsimError(f"{self._path(i)}: damaged ({exc}); delete it and --resume, the chunk runs "
                                "again") from None

    def _load_csv(self, i: int) -> SummaryArrays:
        import pandas as pd

        table = pd.read_csv(self._path(i, ".csv"), keep_default_na=False, na_values=["nan", "NaN"])
        keys = tuple(c for c in table.columns if c not in ("refused", "refused_reason"))
        return SummaryArrays(keys, table[list(keys)].to_numpy(dtype=float), table["refused"].to_numpy(dtype=np.int64),
                             table["refused_reason"].astype(str).tolist())

    def save(self, i: int, chunk: SummaryArrays):
        def write(tmp):
            with open(tmp, "wb") as f:                   # a file, not a name: savez would add .npz
                np.savez(f, keys=np.array(chunk.keys), values=chunk.values, refused=chunk.refused,
                         reasons=np.array(chunk.reasons, dtype=str))
        atomic_write(self._path(i), write)
