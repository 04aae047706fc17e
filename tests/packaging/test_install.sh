#!/bin/sh
# Issue 17: hgp as a user gets it. Installs the build into a temporary prefix, builds the
# examples out of tree against it (find_package and pkg-config), runs them, runs the
# installed programs outside the build tree, and the Python client against the installed
# hgpd. Runs inside a private network namespace (CMakeLists.txt) with ttl=0.
# usage: test_install.sh BUILD_DIR SOURCE_DIR FIXTURE_PROGRAM VENV_PYTHON
set -eu
BUILD=$1 SRC=$2 FIXTURE=$3 PYTHON=$4
. "$SRC/scripts/hgpd_netns.sh"
T=$(mktemp -d)
cleanup() { hgpd_kill; rm -rf "$T"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
pass() { echo "ok: $*"; }
in_private_netns || fail "not in a private network namespace"
P=$T/prefix
cmake --install "$BUILD" --prefix "$P" >"$T/install.log" || { cat "$T/install.log"; fail "cmake --install"; }
for f in include/hgp/hgp.h include/hgp/rollout_request_t.hpp lib/libhgp.a lib/pkgconfig/hgp.pc \
         lib/cmake/hgp/hgpConfig.cmake lib/cmake/hgp/hgpConfigVersion.cmake bin/hgpd bin/hgp-train \
         bin/hgp-client bin/hgp-sim share/hgp/lcm/hgp_rollout_request_t.lcm share/hgp/models/arm_peg.xml \
         share/hgp/scripts/plot_rollout.py lib/python3/dist-packages/hgp/rollout_request_t.py \
         lib/python3/dist-packages/hgp_client/client.py; do
  [ -e "$P/$f" ] || fail "not installed: $f"
done
# The shared library is named by the C API's major version and exports only hgp_*.
major=$(sed -n 's/^#define HGP_API_VERSION_MAJOR \([0-9]*\)/\1/p' "$P/include/hgp/hgp.h")
soname=$(objdump -p "$P/lib/libhgp.so" | awk '/SONAME/ { print $2 }')
[ "$soname" = "libhgp.so.$major" ] || fail "SONAME $soname, expected libhgp.so.$major"
others=$(nm -D --defined-only "$P/lib/libhgp.so" | awk '$2 ~ /[TDBRW]/ && $3 !~ /^hgp_/ && $3 != "HGP_1" { print $3 }')
[ -z "$others" ] || fail "libhgp.so exports more than the C API: $others"
pass "installed; libhgp.so is $soname and exports $(nm -D --defined-only "$P/lib/libhgp.so" | grep -c ' T hgp_') hgp_* functions only"

"$FIXTURE" "$T/model.hgp" "$T/scenario.json" 1 >/dev/null
# find_package(hgp): the C example (shared and static) and the C++ controller loop.
for example in c_rollout controller_loop; do
  cmake -S "$SRC/examples/$example" -B "$T/build-$example" -DCMAKE_PREFIX_PATH="$P" >"$T/$example.log" 2>&1 &&
    cmake --build "$T/build-$example" >>"$T/$example.log" 2>&1 || { cat "$T/$example.log"; fail "building $example"; }
done
"$T/build-c_rollout/c_rollout" "$T/model.hgp" 10 0.5 >"$T/c_rollout.out" || fail "c_rollout"
"$T/build-c_rollout/c_rollout_static" "$T/model.hgp" 10 0.5 >"$T/c_rollout_static.out" || fail "c_rollout_static"
# Every step's mode weights sum to 1 (columns 2..n_modes+1 of the step rows).
n_modes=$(sed -n 's/.* \([0-9]*\) modes.*/\1/p' "$T/c_rollout.out")
awk -v m="$n_modes" '/^ *[0-9]+ / && $2 ~ /^[0-9.]+$/ { s = 0; for (i = 2; i <= m + 1; ++i) s += $i; if (s < 0.9999 || s > 1.0001) bad++; rows++ }
  END { if (rows != 11 || bad) exit 1 }' "$T/c_rollout.out" || { cat "$T/c_rollout.out"; fail "c_rollout's table"; }
grep -v " ms, at most" "$T/c_rollout.out" >"$T/a"; grep -v " ms, at most" "$T/c_rollout_static.out" >"$T/b"
cmp -s "$T/a" "$T/b" || fail "the static and the shared library gave different rollouts"
pass "c_rollout (find_package, shared and static): 11 steps, mode weights sum to 1, same table"
# pkg-config: the same program, compiled by hand.
PKG_CONFIG_PATH="$P/lib/pkgconfig" pkg-config --exists hgp || fail "pkg-config does not find hgp"
cc -std=c11 -o "$T/c_rollout_pc" "$SRC/examples/c_rollout/c_rollout.c" \
  $(PKG_CONFIG_PATH="$P/lib/pkgconfig" pkg-config --cflags --libs hgp) -Wl,-rpath,"$P/lib" || fail "cc with pkg-config"
"$T/c_rollout_pc" "$T/model.hgp" 10 0.5 | grep -v " ms, at most" >"$T/c"
cmp -s "$T/a" "$T/c" || fail "the pkg-config build gave another table"
pass "c_rollout (pkg-config $(PKG_CONFIG_PATH="$P/lib/pkgconfig" pkg-config --modversion hgp)): same table"
"$T/build-controller_loop/controller_loop" "$T/model.hgp" --rate 200 --cycles 40 --horizon 20 >"$T/loop.out" ||
  { cat "$T/loop.out"; fail "controller_loop"; }
grep -q "^40 cycles at 200.0 Hz" "$T/loop.out" && grep -q "failed 0" "$T/loop.out" || { cat "$T/loop.out"; fail "controller_loop's report"; }
pass "controller_loop: $(grep 'latency' "$T/loop.out")"

# The installed programs, run from outside the build tree, find their data under share/hgp.
cd "$T"
for program in hgpd hgp-train hgp-client hgp-sim $([ -x "$P/bin/hgp-bench" ] && echo hgp-bench); do
  "$P/bin/$program" --help >/dev/null 2>&1 || fail "$program --help"
done
"$P/bin/hgp-sim" arm --seed 1 --out "$T/arm" >"$T/sim.log" 2>&1 || { cat "$T/sim.log"; fail "installed hgp-sim arm"; }
pass "installed programs answer --help; the installed hgp-sim simulates the arm from the prefix"

# The Python client against the installed hgpd.
BIN=$P/bin
hgpd_start "$T/hgpd.log" --model "$T/model.hgp" --workers 1 || fail "hgpd did not start"
hgpd_answers --scenario "$T/scenario.json" --seed 7 --timeout-ms 2000 --quiet --out "$T/reply.json" ||
  fail "hgpd does not answer hgp-client"
PYTHONPATH="$P/lib/python3/dist-packages" "$PYTHON" "$SRC/tests/packaging/check_python_client.py" \
  "$T/scenario.json" "$T/reply.json" "$HGP_LCM_URL" || fail "the Python client"
PYTHONPATH="$P/lib/python3/dist-packages" "$PYTHON" "$SRC/examples/python_client/rollout.py" "$T/scenario.json" \
  --url "$HGP_LCM_URL" --modes >"$T/py.out" || fail "examples/python_client/rollout.py"
pass "examples/python_client/rollout.py: $(head -1 "$T/py.out")"
