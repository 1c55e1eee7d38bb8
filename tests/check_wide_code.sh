#!/bin/sh
# Only the dense kernels' avx2 / avx512 variants may use AVX registers in a default (portable)
# build: any other function with %ymm / %zmm code would stop the program on a CPU without them
# (e.g. an Eigen or standard-library template compiled with the wide flags and merged by the
# linker). Usage: check_wide_code.sh BINARY
set -eu
wide=$(objdump -d -C --no-show-raw-insn "$1" | awk '/^[0-9a-f]+ <.*>:$/ {fn = $0; next} /%[yz]mm/ {print fn}' | sort -u)
kernels=$(printf '%s\n' "$wide" | grep -cE 'mpc::detail::\(anonymous namespace\)::(avx2|avx512)::' || true)
others=$(printf '%s\n' "$wide" | grep -vE 'mpc::detail::\(anonymous namespace\)::(avx2|avx512)::' | grep -v '^$' || true)
echo "functions with AVX code: $kernels in the dense kernels' wide variants"
if [ -n "$others" ]; then
  echo "and outside them:"
  printf '%s\n' "$others"
  exit 1
fi
[ "$kernels" -gt 0 ]
