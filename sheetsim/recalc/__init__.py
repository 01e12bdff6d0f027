"""Independent recalculation of generated workbooks in headless LibreOffice."""

from .libreoffice import (RecalcError, is_error, libreoffice_available, recalculate,
                          save_as)

__all__ = ["RecalcError", "is_error", "libreoffice_available", "recalculate", "save_as"]
