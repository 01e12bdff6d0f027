"""The window a command's comparison with test data was over (--window, compare.window), in
words for the text output and as the object for JSON."""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import SheetsimError

if TYPE_CHECKING:
    from ..compare import Window

# sheetsim.compare (and the lab readers below it) imported where a test is compared: a
# command without test data starts without them


def check_window(args, test) -> None:
    """--window without test data is refused: there is nothing it would apply to."""
    if test is None and getattr(args, "window", None) is not None:
        raise SheetsimError("--window: applies to the comparison with test data; give --test-data (or a "
                            "workbook with a TestData sheet)")


def compared_window(args, frame, test) -> Window | None:
    """The window of the comparison (None without test data)."""
    check_window(args, test)
    if test is None:
        return None
    from ..compare import compared

    return compared(frame, test, args.window)[1]


def window_text(window: Window) -> str:
    """'over 0-1.056 s, while the model applies (the test's 291 rows past it left out; ...)'."""
    from ..compare.window import MODEL_APPLIES

    text = window.words()
    if window.left_out and window.why == MODEL_APPLIES:
        text += f" (the test's {window.left_out} rows past it left out; --window all compares the whole test)"
    elif window.left_out:
        text += f" (the test's {window.left_out} rows outside it left out)"
    return text
