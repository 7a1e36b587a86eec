#!/usr/bin/env bash
# Server CPU time per request: utime and stime of process PID (from /proc/PID/stat) around SECS
# seconds of wrk against http://127.0.0.1:PORT/v1/multiply with bench/http.sh's body (64
# connections). Steadier than requests/s on a shared machine, since it does not depend on how
# much of the CPU the server was given; run it on versor and on the baseline, interleaved.
#
#   bash bench/cpu_per_request.sh PORT PID [SECS, default 3]
#
# Linux only (/proc); needs wrk.
set -euo pipefail
port=$1 pid=$2 secs=${3:-3}
lua=$(mktemp --suffix .lua)
trap 'rm -f "$lua"' EXIT
cat >"$lua" <<'LUA'
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = '{"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 2, "x": 0, "y": -3.4641016151377544, "z": 0}}'
LUA
read -r u0 s0 < <(awk '{print $14, $15}' "/proc/$pid/stat")
out=$(wrk -t2 -c64 -d"${secs}s" -s "$lua" "http://127.0.0.1:$port/v1/multiply")
read -r u1 s1 < <(awk '{print $14, $15}' "/proc/$pid/stat")
reqs=$(awk '/requests in/ {print $1}' <<<"$out")
rps=$(awk '/Requests\/sec/ {print $2}' <<<"$out")
awk -v u="$((u1 - u0))" -v s="$((s1 - s0))" -v n="$reqs" -v r="$rps" -v hz="$(getconf CLK_TCK)" \
  -v port="$port" 'BEGIN {printf "port %s: %.2f us/request (user %.2f, system %.2f), %s requests/s\n",
    port, (u + s) / hz * 1e6 / n, u / hz * 1e6 / n, s / hz * 1e6 / n, r}'
