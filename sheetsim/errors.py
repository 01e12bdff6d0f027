"""User-facing errors: one line that says what is wrong and where; the CLI exits 2."""


class SheetsimError(Exception):
    """A mistake in the user's input (parameter, template, file, option)."""


class ParamError(SheetsimError):
    pass


class SimulationError(SheetsimError):
    """The run itself broke down (a non-finite value): names the column and time."""


class Interrupted(SheetsimError):
    """The user stopped the work (Ctrl-C): says what was kept and how to go on; exit 130."""


class CannotWrite(SheetsimError):
    """The machine refused a write (a full disk, a read-only folder, a name too long): says
    "cannot write PATH: no space left on device"; exit 2."""
