#!/usr/bin/env bash
# Installs Debian's chromium for the browser tests when it is missing (needs root, as in CI).
# Playwright drives this binary; it never downloads a browser of its own.
set -euo pipefail
if dpkg -s chromium >/dev/null 2>&1; then
    exit 0
fi
if [ "$(id -u)" != 0 ]; then
    echo "install_chromium: chromium is missing and this is not root: run 'apt-get install chromium'" >&2
    exit 1
fi
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
