#!/usr/bin/env bash
# Runs every self-test image under qemu (two at a time), prints each log and a summary, and
# exits non-zero if any image failed, faulted or timed out.
# usage: run_all.sh TIMEOUT_S "NAME|DIR|QEMU COMMAND" ...   (DIR holds selftest.elf)
set -u
here=$(cd "$(dirname "$0")" && pwd)
timeout_s=$1
shift
jobs=$(nproc 2>/dev/null || echo 2)
names=() dirs=() pids=()
start=$(date +%s.%N)
run_one() {
    local name=$1 dir=$2 cmd=$3
    local t0 t1 rc
    t0=$(date +%s.%N)
    # shellcheck disable=SC2086
    bash "$here/qemu_run.sh" "$timeout_s" "$dir/selftest.log" $cmd -kernel "$dir/selftest.elf" >/dev/null
    rc=$?
    t1=$(date +%s.%N)
    printf '%s %s\n' "$rc" "$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.2f", b - a}')" >"$dir/selftest.rc"
}
for spec in "$@"; do
    IFS='|' read -r name dir cmd <<<"$spec"
    rm -f "$dir/selftest.rc" "$dir/selftest.pass"
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
    run_one "$name" "$dir" "$cmd" &
    names+=("$name")
    dirs+=("$dir")
done
wait
fail=0
for i in "${!names[@]}"; do
    echo "== ${names[$i]} (${dirs[$i]}/selftest.log)"
    cat "${dirs[$i]}/selftest.log"
done
echo "== summary"
for i in "${!names[@]}"; do
    read -r rc secs <"${dirs[$i]}/selftest.rc"
    case "$rc" in
        0) verdict=PASS; touch "${dirs[$i]}/selftest.pass" ;;
        124) verdict="TIMEOUT"; fail=1 ;;
        99) verdict="FAULT"; fail=1 ;;
        *) verdict="FAIL (exit $rc)"; fail=1 ;;
    esac
    printf '%-20s %-16s %6.2f s\n' "${names[$i]}" "$verdict" "$secs"
done
end=$(date +%s.%N)
printf 'all self-tests: %s in %s s\n' "$([ $fail -eq 0 ] && echo PASS || echo FAIL)" "$(awk -v a="$start" -v b="$end" 'BEGIN{printf "%.1f", b - a}')"
exit $fail
