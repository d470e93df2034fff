#!/usr/bin/env bash
# Runs one target image under qemu with a time limit; its semihosting exit status is the
# verdict. usage: qemu_run.sh TIMEOUT_S LOGFILE QEMU_COMMAND... (the command ends with -kernel ELF)
# Writes the image's console output to LOGFILE and stdout; exit status 124 means time-out.
set -u
timeout_s=$1
log=$2
shift 2
mkdir -p "$(dirname "$log")"
timeout --kill-after=5 "$timeout_s" "$@" >"$log" 2>&1
rc=$?
cat "$log"
if [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ]; then
    echo "qemu_run: TIMEOUT after ${timeout_s} s: $*" | tee -a "$log" >&2
    exit 124
fi
exit "$rc"
