"""The engine: the model's columns run as a loop, one run or many.

From the bottom up, each module with one job:
- ``choice``: which engine (compiled or plain Python) and what a
  compile costs here;
- ``derived``: the derived values (the Parameters sheet's formula cells) in plain Python;
- ``summary``: a run's headline results from its rows;
- ``jit``: the compiled engine's runtime (LLVM IR from ``expr.to_llvm``, compiled and
  cached on disk, each entry checked by ``objcache`` before it is loaded);
- ``loops``: the generated loops, specialised on a run's switches, each engine built
  when it pays;
- ``run``: a single run (``simulate``);
- ``kernel``: many variants' summaries in one call of the batch kernel;
- ``batch``: ``simulate_batch``, the public face of many runs.
"""
from .batch import BatchResult, grid, simulate_batch, variants_from
from .choice import COMPILE_SECONDS, ENGINES, compile_estimate, resolve
from .derived import derived_env, derived_values
from .kernel import kernel_series, kernel_summaries
from .loops import Loops, loops_for, loops_of, prepare, switches_of
from .run import loop_inputs, n_rows, rows_of, run_array, simulate
from .summary import as_summary, finish_summary, summarize, summarize_array, summary_columns

__all__ = ["BatchResult", "COMPILE_SECONDS", "ENGINES", "Loops", "as_summary", "compile_estimate", "derived_env",
           "derived_values", "finish_summary", "grid", "kernel_series", "kernel_summaries", "loop_inputs", "loops_for", "loops_of",
           "n_rows", "prepare", "rows_of", "resolve", "run_array", "simulate", "simulate_batch", "summarize", "summarize_array",
           "summary_columns", "switches_of", "variants_from"]
