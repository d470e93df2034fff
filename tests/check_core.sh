#!/usr/bin/env bash
# Checks of the firmware (make check-core):
# 1. the objects of firmware/core and firmware/loop (the arguments): no heap
#    (malloc/calloc/realloc/free), no writable globals (data/bss symbols);
# 2. the core and the loop include no OS header (only math, stddef, stdint, stdbool, float,
#    limits), the frame layer no more than those and string.h;
# 3. the include direction: core <- loop <- frames <- ports. A file of a layer includes
#    headers of its own layer or of the layers below it, never above; nothing under firmware/
#    includes a header of sil/ or tests/ (generated codecs: the CAN codec from the frame
#    layer up, the LCM types and channels in the Linux node port only).
# FIRMWARE_ROOT (default: firmware) lets tests/check_core_selftest.sh run the checks on a copy.
set -eu
root=${FIRMWARE_ROOT:-firmware}
top=$(cd "$root/.." && pwd)
fail=0
for o in "$@"; do
    case "$o" in */core/*|*/loop/*) ;; *) echo "check_core: $o is not a core/loop object"; fail=1; continue;; esac
    heap=$(nm -u "$o" | awk '{print $2}' | grep -E '^(malloc|calloc|realloc|free|aligned_alloc|posix_memalign)$' || true)
    if [ -n "$heap" ]; then echo "check_core: $o references the heap: $heap"; fail=1; fi
    # data objects in writable sections (.data, .bss, common); .data.rel.ro holds constant
    # pointer tables that are read-only after relocation (position-independent builds)
    glob=$(objdump -t "$o" | awk '$0 ~ / O / { sec = $(NF-2); if ((sec ~ /^\.(t?data|t?bss|sdata|sbss)/ && sec !~ /^\.data\.rel\.ro/) || sec == "*COM*") print $NF }' || true)
    if [ -n "$glob" ]; then echo "check_core: $o has writable globals: $glob"; fail=1; fi
done
bad=$(grep -hE '^\s*#\s*include\s*<' "$root"/core/*.[ch] "$root"/loop/*.[ch] 2>/dev/null \
      | grep -vE '<(math|stddef|stdint|stdbool|float|limits)\.h>' || true)
if [ -n "$bad" ]; then echo "check_core: core/loop include non-allowed headers:"; echo "$bad"; fail=1; fi
bad=$(grep -hE '^\s*#\s*include\s*<' "$root"/frames/*.[ch] 2>/dev/null \
      | grep -vE '<(math|stddef|stdint|stdbool|float|limits|string)\.h>' || true)
if [ -n "$bad" ]; then echo "check_core: the frame layer includes non-allowed headers:"; echo "$bad"; fail=1; fi

# layer of a firmware path: 0 core, 1 loop, 2 frames, 3 ports (examples: 3, they embed the core)
layer() {
    case "$1" in
        "$root"/core/*) echo 0;; "$root"/loop/*) echo 1;; "$root"/frames/*) echo 2;; *) echo 3;;
    esac
}
names=(core loop frames ports)
n_files=0
while IFS= read -r f; do
    n_files=$((n_files + 1))
    L=$(layer "$f")
    while IFS= read -r h; do
        [ -n "$h" ] || continue
        # where the header lives: the including file's folder first (as the compiler does),
        # then the firmware folders, then the generated codecs, then sil/ and tests/
        hit=""
        if [ -e "$(dirname "$f")/$h" ]; then hit="$(dirname "$f")/$h"; fi
        if [ -z "$hit" ]; then hit=$(find "$root" -name "$(basename "$h")" -path "*$h" 2>/dev/null | head -1); fi
        if [ -n "$hit" ]; then
            HL=$(layer "$hit")
            if [ "$HL" -gt "$L" ]; then
                echo "check_core: back-arrow: $f (${names[$L]}) includes $h (${names[$HL]})"; fail=1
            fi
            continue
        fi
        other=$(cd "$top" && find sil tests tools -name "$(basename "$h")" 2>/dev/null | head -1)
        if [ -n "$other" ]; then
            echo "check_core: $f includes $h from $other (firmware never includes sil/, tests/ or tools/)"; fail=1
            continue
        fi
        case "$h" in
            navctl_can.h) if [ "$L" -lt 2 ]; then echo "check_core: $f (${names[$L]}) includes the CAN codec $h"; fail=1; fi;;
            channels.h|navctl_*_t.h|lcm/*) case "$f" in "$root"/ports/linux/node/*) ;; *)
                echo "check_core: $f includes the LCM header $h outside the node port"; fail=1;; esac;;
            *) echo "check_core: $f includes $h, found nowhere"; fail=1;;
        esac
    done < <(sed -nE 's/^\s*#\s*include\s*"([^"]+)".*/\1/p' "$f")
done < <(find "$root" -name '*.[ch]' | sort)
if grep -rn 'sil/' "$root" >/dev/null 2>&1; then
    echo "check_core: firmware/ names sil/:"; grep -rn 'sil/' "$root"; fail=1
fi
if [ $fail -ne 0 ]; then exit 1; fi
echo "check_core: $# objects: no heap, no writable globals, no OS headers;" \
     "$n_files firmware files: includes point down only (core <- loop <- frames <- ports), none into sil/ or tests/"
