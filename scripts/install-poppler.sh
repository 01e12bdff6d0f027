#!/bin/sh
# Install poppler's pdftotext: tests/test_workbook_pdf.py measures the text heights of a
# workbook LibreOffice printed to PDF (pdftotext -bbox).
# Idempotent: exits at once when pdftotext is already there.
set -eu

if [ -x /usr/bin/pdftotext ]; then
    echo "install-poppler: /usr/bin/pdftotext already present, nothing to do"
    exit 0
fi

sh "$(dirname "$0")/apt-install.sh" install-poppler poppler-utils

if [ -x /usr/bin/pdftotext ]; then
    echo "install-poppler: done"
else
    echo "install-poppler: installed, but /usr/bin/pdftotext is missing" >&2
    exit 1
fi
