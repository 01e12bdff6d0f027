#!/bin/sh
# Install Gnumeric's ssconvert: tests/test_readback.py checks that a workbook Gnumeric
# converted (its own XML spelling of every formula) reads back as unedited.
# Idempotent: exits at once when ssconvert is already there.
set -eu

if [ -x /usr/bin/ssconvert ]; then
    echo "install-gnumeric: /usr/bin/ssconvert already present, nothing to do"
    exit 0
fi

sh "$(dirname "$0")/apt-install.sh" install-gnumeric gnumeric

if [ -x /usr/bin/ssconvert ]; then
    echo "install-gnumeric: done"
else
    echo "install-gnumeric: installed, but /usr/bin/ssconvert is missing" >&2
    exit 1
fi
