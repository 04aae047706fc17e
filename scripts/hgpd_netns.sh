# hgpd_netns.sh - sourced (sh or bash) by every script and test that talks to hgpd over LCM,
# which is UDP multicast: the URL (ttl=0: no datagram leaves the host), a private network
# namespace whose only interface is loopback, and hgpd started, waited for and stopped.
# hgpd_start and hgpd_answers run the programs in $BIN.

HGP_LCM_URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
HGPD_PID=

# run_in_private_netns COMMAND...: runs COMMAND in a new network namespace with loopback up
# and multicast routed to it, with HGP_IN_NETNS=1; through sudo when not root (which resets
# the environment: give COMMAND what it needs as arguments or through env).
run_in_private_netns() {
  set -- unshare --net env HGP_IN_NETNS=1 \
    sh -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$@"' sh "$@"
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

# True in a network namespace whose only interface is lo.
in_private_netns() {
  [ "$(awk -F: 'NR > 2 { gsub(/ /, "", $1); print $1 }' /proc/net/dev)" = lo ]
}

# hgpd_start LOG FLAG...: starts $BIN/hgpd on HGP_LCM_URL with FLAG..., its stderr appended to
# LOG (emptied first), its pid in HGPD_PID, and waits HGPD_START_SECONDS (default 10: ASan
# builds start slowly) for "serving on". Fails, the log on stderr, if hgpd exits or is late.
hgpd_start() {
  local log=$1 ticks=$((${HGPD_START_SECONDS:-10} * 20))
  shift
  : >"$log"
  "$BIN/hgpd" --lcm-url "$HGP_LCM_URL" "$@" 2>>"$log" &
  HGPD_PID=$!
  until grep -q "serving on" "$log"; do
    if ! kill -0 "$HGPD_PID" 2>/dev/null || [ "$ticks" -le 0 ]; then
      echo "hgpd did not start serving:" >&2
      cat "$log" >&2
      return 1
    fi
    ticks=$((ticks - 1))
    sleep 0.05
  done
}

# hgpd_answers CLIENT_FLAG...: one hgp-client request with CLIENT_FLAG..., its output
# dropped, tried up to 5 times: the first request after hgpd joins the multicast group is
# lost now and then (daemon/README.md), and a client retries.
hgpd_answers() {
  local tries=1
  until "$BIN/hgp-client" --lcm-url "$HGP_LCM_URL" "$@" >/dev/null 2>&1; do
    [ "$tries" -lt 5 ] || return 1
    echo "info: a request after hgpd's start unanswered, retry $tries" >&2
    tries=$((tries + 1))
  done
}

# Stops hgpd with SIGTERM (it drains and exits 0) and returns its exit status.
hgpd_stop() {
  local rc=0
  kill -TERM "$HGPD_PID"
  wait "$HGPD_PID" || rc=$?
  HGPD_PID=
  return "$rc"
}

# For EXIT traps: ends hgpd if it still runs.
hgpd_kill() {
  [ -z "$HGPD_PID" ] || kill "$HGPD_PID" 2>/dev/null || true
  HGPD_PID=
}
