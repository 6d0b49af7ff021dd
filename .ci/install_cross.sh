#!/usr/bin/env bash
# Installs what the win64 and valgrind tests need on a fresh Debian machine of this project's
# kind (run as root): the mingw-w64 cross C compiler (the linker of Rust's
# x86_64-pc-windows-gnu target and the compiler of the Windows test harness), Wine to run that
# harness, valgrind for the memcheck test, and the Rust target itself. Idempotent and quiet:
# each step runs only when what it installs is missing, so a second run costs a few checks.
#
#   bash .ci/install_cross.sh
set -euo pipefail

need=()
command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 || need+=(gcc-mingw-w64-x86-64)
# wine64's loader is not on PATH (/usr/lib/wine/wine64): ask dpkg rather than `command -v`.
dpkg-query -W -f='${Status}' wine64 2>/dev/null | grep -q 'install ok installed' || need+=(wine64)
command -v valgrind >/dev/null 2>&1 || need+=(valgrind)
if [ ${#need[@]} -gt 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    log=$(mktemp)
    # apt and debconf talk on stderr even with -qq: keep it for a failure only.
    if ! { apt-get update -qq && apt-get install -y -qq --no-install-recommends "${need[@]}"; } \
        >"$log" 2>&1; then
        cat "$log" >&2
        rm -f "$log"
        exit 1
    fi
    rm -f "$log"
fi

if ! command -v rustup >/dev/null 2>&1; then
    echo "install_cross.sh: rustup not found: add the Rust target x86_64-pc-windows-gnu" \
        "to this toolchain by hand" >&2
    exit 1
fi
if ! rustup target list --installed | grep -qx x86_64-pc-windows-gnu; then
    if ! out=$(rustup target add x86_64-pc-windows-gnu 2>&1); then
        echo "$out" >&2
        exit 1
    fi
fi
