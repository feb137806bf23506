#!/usr/bin/env bash
# Runs every cargo-fuzz target of fuzz/ for a set time and reports executions and time per target.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 600 s, every target)
#
# Env: FUZZ_JOBS (targets run at once, default 2), FUZZ_NICE (default 10), CARGO_TARGET_DIR,
# FUZZ_NO_BUILD=1 (run the binaries already built).
# Needs cargo-fuzz (`cargo install cargo-fuzz`); nightly's -Z flags come from RUSTC_BOOTSTRAP=1 on
# the stable toolchain. Each target gets -rss_limit_mb=2048 and -timeout=10 (seconds per input).
# Seeds: fuzz/corpus/<target>/ is filled on first use by the make_seeds example and the small files
# of ../shared/data. A crash, leak, timeout or out-of-memory input is copied to
# fuzz/crashes/<target>/: turn it into a regression test under crates/<c>/tests/data/fuzz/.
# Not part of CI.
set -euo pipefail

secs=${1:-600}
shift || true
root=$(cd "$(dirname "$0")/.." && pwd)
fuzz="$root/fuzz"
shared="$root/../shared/data"
jobs=${FUZZ_JOBS:-2}
nice_level=${FUZZ_NICE:-10}
export RUSTC_BOOTSTRAP=1
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$fuzz/target}
cd "$fuzz"

if [ $# -gt 0 ]; then
    targets=("$@")
else
    mapfile -t targets < <(cargo fuzz list)
fi

# Seeds.
if [ ! -d corpus ]; then
    echo "== writing seeds to fuzz/corpus"
    CARGO_TARGET_DIR="$CARGO_TARGET_DIR/seeds" nice -n "$nice_level" \
        cargo run --quiet --example make_seeds -- corpus
    if [ -d "$shared" ]; then
        for ext in ply pcd stl obj e57; do
            find "$shared" -maxdepth 3 -type f -iname "*.$ext" -size -64k \
                -exec cp -n {} "corpus/$ext/" \;
        done
        find "$shared" -maxdepth 3 -type f \( -iname '*.yml' -o -iname '*.yaml' \) -size -64k \
            -exec cp -n {} corpus/opencv_yaml/ \;
    fi
fi

echo "== building ${#targets[@]} targets (release, debug assertions, AddressSanitizer)"
if [ "${FUZZ_NO_BUILD:-0}" = 1 ]; then
    echo "   (FUZZ_NO_BUILD=1: the binaries as they are)"
elif [ $# -gt 0 ]; then
    for t in "${targets[@]}"; do nice -n "$nice_level" cargo fuzz build -O -a "$t"; done
else
    nice -n "$nice_level" cargo fuzz build -O -a
fi

mkdir -p logs crashes
run_one() {
    local t=$1
    mkdir -p "corpus/$t" "artifacts/$t"
    local start end
    start=$(date +%s)
    # The binary itself, not `cargo fuzz run`, which would rebuild whatever changed meanwhile.
    ASAN_OPTIONS=detect_odr_violation=0 nice -n "$nice_level" "$bin_dir/$t" "corpus/$t" \
        -max_total_time="$secs" -rss_limit_mb=2048 -timeout=10 -max_len=65536 \
        -print_final_stats=1 -artifact_prefix="artifacts/$t/" >"logs/$t.log" 2>&1 || true
    end=$(date +%s)
    local execs
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "logs/$t.log" | grep -o '[0-9]*$' | tail -1)
    local found=0
    for f in artifacts/"$t"/*; do
        [ -e "$f" ] || continue
        mkdir -p "crashes/$t"
        cp -n "$f" "crashes/$t/"
        found=$((found + 1))
    done
    printf '%-12s %6ss %12s execs %3s crash files (artifacts/%s)\n' \
        "$t" "$((end - start))" "${execs:-?}" "$found" "$t"
}
export -f run_one
bin_dir="$CARGO_TARGET_DIR/x86_64-unknown-linux-gnu/release"
export secs nice_level bin_dir

echo "== running each target ${secs}s, $jobs at a time (logs in fuzz/logs/)"
printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one {}' | tee "logs/summary.txt"
if compgen -G "crashes/*/*" >/dev/null; then
    echo "== crash inputs to turn into regression tests:"
    ls -1 crashes/*/*
fi
