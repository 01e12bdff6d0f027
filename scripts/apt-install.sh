#!/bin/sh
# Install Debian packages for a test tool: sh scripts/apt-install.sh WHO PACKAGE...
# (WHO names the calling script in messages).  As root, or through sudo; tries the install
# first and runs apt-get update only when the package lists are missing or stale.
set -eu

WHO=$1
shift

if [ "$(id -u)" -eq 0 ]; then
    SUDO=
elif command -v sudo >/dev/null 2>&1; then
    SUDO=sudo
else
    echo "$WHO: not root and sudo not found; install the Debian packages $*" >&2
    exit 1
fi

install() {
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "$@"
}

echo "$WHO: installing $*"
if ! install "$@"; then
    echo "$WHO: package not found or stale lists; running apt-get update"
    $SUDO apt-get update
    install "$@"
fi
