#!/usr/bin/env bash
# Checks the objects of firmware/core and firmware/loop: no heap (malloc/calloc/realloc/free),
# no writable globals (data/bss symbols), and that the core sources include no OS header.
set -eu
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
bad=$(grep -hE '^\s*#\s*include\s*<' firmware/core/*.[ch] firmware/loop/*.[ch] 2>/dev/null \
      | grep -vE '<(math|stddef|stdint|stdbool|float|limits)\.h>' || true)
if [ -n "$bad" ]; then echo "check_core: core/loop include non-allowed headers:"; echo "$bad"; fail=1; fi
if [ $fail -ne 0 ]; then exit 1; fi
echo "check_core: $# objects: no heap, no writable globals, no OS headers"
