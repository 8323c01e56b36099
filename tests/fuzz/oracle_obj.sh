#!/bin/sh
# oracle_obj.sh OUT.o CC SRC... -- CFLAGS... — one relocatable object of SRC compiled with
# CFLAGS (the fuzzers' ASan + UBSan flags, without libFuzzer's coverage instrumentation), every
# global symbol it defines renamed with the prefix fzo_ (tests/fuzz/fuzz_oracle.h declares them).
# A harness links it next to the instrumented code under test and runs its reference side
# (fuzz_app.c: the byte-wise node and the oracles) on this copy: same code, same sanitizers, but
# its comparisons and edges do not cost coverage callbacks nor steer the fuzzer (mk/fuzz.mk).
set -eu
out=$1
cc=$2
shift 2
srcs=""
while [ "$#" -gt 0 ] && [ "$1" != "--" ]; do
    srcs="$srcs $1"
    shift
done
[ "$#" -gt 0 ] || { echo "usage: $0 OUT.o CC SRC... -- CFLAGS..." >&2; exit 2; }
shift # the flags are "$@" from here on, quoted as the caller quoted them
dir=$out.d
rm -rf "$dir"
mkdir -p "$dir"
for src in $srcs; do
    "$cc" "$@" -c "$src" -o "$dir/$(basename "$src" .c).o"
done
ld -r "$dir"/*.o -o "$dir/all.o"
nm -g --defined-only "$dir/all.o" | awk '{ print $3 " fzo_" $3 }' > "$dir/syms"
objcopy --redefine-syms="$dir/syms" "$dir/all.o" "$out"
