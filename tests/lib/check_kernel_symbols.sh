#!/bin/sh
# check_kernel_symbols.sh OBJECT... - every symbol a per-instruction-set kernel object
# defines or keeps weak (an inline copy the linker may choose) must live in its own path's
# namespace hgp::isa_<name>: a shared inline function compiled with AVX-512 there could be
# the copy an SSE2 machine runs (kernel_table.hpp). Local symbols (anonymous namespaces)
# are private to the object and fine, and so are the sanitizers' own data symbols (ASan's
# ODR indicators __odr_asan.*: no code).
set -eu
status=0
for object in "$@"; do
  path=$(echo "$object" | sed -n 's/.*hgp_kernels_\([a-z0-9]*\).*/\1/p')
  bad=$(nm -C --defined-only "$object" | awk '$2 ~ /^[TDRBWVuiS]$/ && $3 !~ /^__(odr_asan|asan|ubsan|sancov)/' |
        grep -v "hgp::isa_$path::" || true)
  if [ -n "$bad" ]; then
    echo "$object: symbols outside hgp::isa_$path:" >&2
    echo "$bad" >&2
    status=1
  fi
done
[ $status -eq 0 ] && echo "kernel objects: every global or weak symbol in its path's namespace ($# objects)"
exit $status
