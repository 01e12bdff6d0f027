#!/bin/sh
# Install headless Chromium (Debian's package) for the report's browser tests, and Pango,
# which WeasyPrint (report --pdf, the pdf extra) loads at run time
# (tests/test_report.py drives it through playwright with executable_path=/usr/bin/chromium;
# playwright's own browser download is never used).
# Idempotent: exits at once when Chromium is already usable.
set -eu

CHROMIUM=/usr/bin/chromium

ready() {
    [ -x "$CHROMIUM" ] && "$CHROMIUM" --headless --no-sandbox --version >/dev/null 2>&1 \
        && ldconfig -p | grep -q 'libpangoft2-1.0.so.0'
}

if ready; then
    echo "install-chromium: $CHROMIUM already present, nothing to do"
    exit 0
fi

sh "$(dirname "$0")/apt-install.sh" install-chromium chromium libpango-1.0-0 libpangoft2-1.0-0

if ready; then
    echo "install-chromium: done ($("$CHROMIUM" --version 2>/dev/null | head -n 1))"
else
    echo "install-chromium: installed, but '$CHROMIUM --version' still fails" >&2
    exit 1
fi
