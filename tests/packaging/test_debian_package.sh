#!/bin/sh
# Issue 17: cpack -G DEB makes a package of everything `cmake --install` ships, under /usr,
# whose dependencies are Debian packages. (Installing it is a manual step: see the README.)
# usage: test_debian_package.sh BUILD_DIR
set -eu
BUILD=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cpack -G DEB --config "$BUILD/CPackConfig.cmake" -B "$T" >"$T/cpack.log" 2>&1 || { cat "$T/cpack.log"; fail "cpack"; }
deb=$(ls "$T"/hgp_*.deb) || fail "no hgp_*.deb"
dpkg-deb -c "$deb" | awk '{ print $6 }' >"$T/files"
for f in ./usr/bin/hgpd ./usr/bin/hgp-train ./usr/bin/hgp-client ./usr/bin/hgp-sim ./usr/include/hgp/hgp.h \
         ./usr/lib/libhgp.a ./usr/lib/pkgconfig/hgp.pc ./usr/lib/cmake/hgp/hgpConfig.cmake \
         ./usr/share/hgp/models/arm_peg.xml ./usr/share/hgp/lcm/hgp_rollout_request_t.lcm \
         ./usr/lib/python3/dist-packages/hgp_client/client.py; do
  grep -qx "$f" "$T/files" || fail "$deb lacks $f"
done
dpkg-deb -x "$deb" "$T/root"
# The shared library carries the packaged header's API version.
api() { sed -n "s/^#define HGP_API_VERSION_$1 \([0-9]*\)/\1/p" "$T/root/usr/include/hgp/hgp.h"; }
library="./usr/lib/libhgp.so.$(api MAJOR).$(api MINOR).0"
grep -qx "$library" "$T/files" || fail "$deb lacks $library"
grep -qx "prefix=/usr" "$T/root/usr/lib/pkgconfig/hgp.pc" || fail "hgp.pc's prefix is not /usr"
depends=$(dpkg-deb -f "$deb" Depends)
for p in liblcm1 libmujoco libsvm3 libstdc++6 python3-matplotlib; do
  echo "$depends" | grep -q "$p" || fail "Depends lacks $p: $depends"
done
echo "ok: $(basename "$deb"), $(wc -l <"$T/files") entries, Depends: $depends"
