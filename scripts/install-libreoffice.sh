#!/bin/sh
# Install headless LibreOffice Calc + the UNO bridge used by sheetsim.recalc.
# Idempotent: exits at once when both are already usable.
set -eu

SOFFICE=/usr/bin/soffice
UNO_PYTHON=/usr/bin/python3   # Debian's python3-uno only works with this interpreter

ready() {
    [ -x "$SOFFICE" ] && "$UNO_PYTHON" -c 'import uno' >/dev/null 2>&1
}

if ready; then
    echo "install-libreoffice: $SOFFICE and python3-uno already present, nothing to do"
    exit 0
fi

sh "$(dirname "$0")/apt-install.sh" install-libreoffice libreoffice-calc-nogui python3-uno

if ready; then
    echo "install-libreoffice: done ($("$SOFFICE" --version 2>/dev/null | head -n 1))"
else
    echo "install-libreoffice: installed, but $SOFFICE or '$UNO_PYTHON -c \"import uno\"' still fails" >&2
    exit 1
fi
