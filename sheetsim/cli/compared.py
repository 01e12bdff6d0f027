"""The window a command's comparison with test data was over (--window, compare.window), in
words for the text output and as the object for JSON."""
from __future__ import annotations

from ..compare import Window, compared
from ..compare.window import MODEL_APPLIES
from ..errors import SheetsimError


def check_window(args, test) -> None:
    """--window without test data is refused: there is nothing it would apply to."""
    if test is None and getattr(args, "window", None) is not None:
        raise SheetsimError("--window: applies to the comparison with test data; give --test-data (or a "
                            "workbook with a TestData sheet)")


def compared_window(args, frame, test) -> Window | None:
    """The window of the comparison (None without test data)."""
    check_window(args, test)
    return None if test is None else compared(frame, test, args.window)[1]


def window_text(window: Window) -> str:
    """'over 0-1.056 s, while the model applies (the test's 291 rows past it left out; ...)'."""
    text = window.words()
    if window.left_out and window.why == MODEL_APPLIES:
        text += f" (the test's {window.left_out} rows past it left out; --window all compares the whole test)"
    elif window.left_out:
        text += f" (the test's {window.left_out} rows outside it left out)"
    return text
