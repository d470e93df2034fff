#!/usr/bin/env bash
# Shows that tests/check_core.sh can fail: runs its include checks on copies of firmware/ with
# one back-arrow each (a core header including a loop header, the loop including a frame-layer
# header, a frame-layer file including a port header, a port including a plant twin of sil/, a
# comment naming sil/) and expects every copy to be refused, and the unmodified copy accepted.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() {  # $1 = case name, $2 = file to edit (relative to firmware/), $3 = line to add
    rm -rf "$work/t" && mkdir -p "$work/t"
    cp -r "$here/firmware" "$work/t/firmware"
    for d in sil tests tools; do ln -s "$here/$d" "$work/t/$d"; done
    if [ -n "$2" ]; then printf '%s\n' "$3" >> "$work/t/firmware/$2"; fi
    FIRMWARE_ROOT="$work/t/firmware" bash "$here/tests/check_core.sh" > "$work/out" 2>&1
}
if ! run clean "" ""; then cat "$work/out"; echo "check_core_selftest: the clean copy is refused"; exit 1; fi
fail=0
while IFS='|' read -r name file line; do
    if run "$name" "$file" "$line"; then
        echo "check_core_selftest: $name: not detected"; fail=1
    else
        echo "check_core_selftest: $name: refused ($(grep -m1 check_core: "$work/out" | cut -c1-90)...)"
    fi
done <<'CASES'
core includes loop|core/mfac.h|#include "node.h"
loop includes frames|loop/node.c|#include "can_frames.h"
frames include a port|frames/can_frames.c|#include "can_port.h"
port includes a plant twin|ports/linux/cli.c|#include "tracking_plant.h"
baremetal includes the test world|ports/baremetal/bm_io.c|#include "world.h"
core includes an OS header|core/apf.c|#include <stdio.h>
comment names sil/|ports/linux/json.c|/* see sil/plants */
CASES
exit $fail
