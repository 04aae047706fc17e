#!/usr/bin/env bash
# Serves MODEL with hgpd and asks it for one rollout of SCENARIO with hgp-client, inside a
# private network namespace (LCM is UDP multicast; ttl=0 and the namespace keep it here).
#   scripts/demo_daemon.sh MODEL SCENARIO [OUT_DIR]
# Writes OUT_DIR/daemon_rollout.json, OUT_DIR/daemon_rollout.csv and OUT_DIR/hgpd.log
# (OUT_DIR defaults to the model's folder). Programs come from ${BUILD_DIR:-build}/bin.
# Needs root (unshare --net). Exit status: hgp-client's.
set -euo pipefail
if [ $# -lt 2 ] || [ $# -gt 3 ]; then
  echo "usage: $0 MODEL SCENARIO [OUT_DIR]" >&2
  exit 2
fi
cd "$(dirname "$0")/.."
MODEL=$(realpath "$1")
SCENARIO=$(realpath "$2")
OUT=$(realpath -m "${3:-$(dirname "$MODEL")}")
BIN=$(realpath "${BUILD_DIR:-build}/bin")
. scripts/hgpd_netns.sh
for f in "$MODEL" "$SCENARIO" "$BIN/hgpd" "$BIN/hgp-client"; do
  [ -e "$f" ] || { echo "demo_daemon: missing $f" >&2; exit 2; }
done
mkdir -p "$OUT"

if [ "${HGP_IN_NETNS:-}" != 1 ]; then
  run_in_private_netns env BUILD_DIR="$BIN/.." "$0" "$MODEL" "$SCENARIO" "$OUT"
  exit
fi

trap hgpd_kill EXIT
hgpd_start "$OUT/hgpd.log" --model "$MODEL"
sed 's/^/  /' "$OUT/hgpd.log"

set +e
"$BIN/hgp-client" --scenario "$SCENARIO" --lcm-url "$HGP_LCM_URL" --seed 1 --out "$OUT/daemon_rollout.json"
rc=$?
"$BIN/hgp-client" --scenario "$SCENARIO" --lcm-url "$HGP_LCM_URL" --seed 1 --quiet --out "$OUT/daemon_rollout.csv"
set -e
hgpd_stop || { echo "demo_daemon: hgpd did not exit cleanly" >&2; exit 1; }
trap - EXIT
tail -n 2 "$OUT/hgpd.log" | sed 's/^/  /'
echo "demo_daemon: rollout written to $OUT/daemon_rollout.json and .csv"
exit $rc
