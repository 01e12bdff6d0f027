"""Any name of the model explained: what it is, its formula (Excel and Python), what it
reads and what reads it, and its value at a time (``describe``); who reads whom and the
walks over those references (``reads``).  Above the engine and the workbook: it runs the
model and prints the workbook's own formulas."""
from .describe import KINDS, explain, python_eval, python_text
from .reads import Index, all_names, chain, inputs_of, path, references, summary_reads

__all__ = ["Index", "KINDS", "all_names", "chain", "explain", "inputs_of", "path", "python_eval", "python_text",
           "references", "summary_reads"]
