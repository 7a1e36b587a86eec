#!/usr/bin/env bash
# CORS from a real browser: versor started with --cors-allow-origin for one loopback origin, the
# same page served from that origin and from another one (another port is another origin), each
# loaded in headless Chromium (Debian's chromium), whose script POSTs JSON to versor (so the
# browser sends a preflight first) and writes what it got into the page. From the allowed
# origin the answer is read; from the other the browser blocks it. About 10 s.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
[ -x "$CHROMIUM" ] || { echo "$CHROMIUM is missing: apt-get install chromium" >&2; exit 1; }
read -r allowed other < <(free_ports 2)
start_versor --cors-allow-origin "http://127.0.0.1:$allowed"

site=$(mktemp -d -t versor-cors.XXXXXX)
cat >"$site/cors.html" <<HTML
<!doctype html>
<title>cors</title>
<pre id="out">pending</pre>
<script>
fetch("$HTTP_URL/v1/multiply", {
  method: "POST",
  headers: {"Content-Type": "application/json", "X-Request-Id": "cors-browser-1"},
  body: JSON.stringify({a: {"w": 1, "x": 0, "y": 0, "z": 0}, b: {"w": 0, "x": 1, "y": 0, "z": 0}}),
})
  .then(r => r.json().then(j => "CORS-OK " + r.status + " " + JSON.stringify(j.quaternion)
                          + " id=" + r.headers.get("x-request-id")))
  .catch(e => "CORS-BLOCKED " + e.name)
  .then(t => { document.getElementById("out").textContent = t; });
</script>
HTML
for port in "$allowed" "$other"; do
    python3 -m http.server --bind 127.0.0.1 --directory "$site" "$port" >/dev/null 2>&1 &
    PIDS+=($!)
done
for port in "$allowed" "$other"; do
    for _ in $(seq 1 50); do curl -fsS -o /dev/null "http://127.0.0.1:$port/cors.html" 2>/dev/null && break; sleep 0.1; done
done

page() { # port -> the page's text after its script ran
    local profile
    profile=$(mktemp -d -t versor-chromium.XXXXXX)
    timeout 60 "$CHROMIUM" --headless --no-sandbox --disable-gpu --no-first-run \
        --disable-background-networking --disable-component-update --disable-sync \
        --user-data-dir="$profile" --virtual-time-budget=10000 --dump-dom \
        "http://127.0.0.1:$1/cors.html" 2>/dev/null | sed -n 's:.*<pre id="out">\(.*\)</pre>.*:\1:p'
    rm -rf "$profile"
}

got=$(page "$allowed")
say "from the allowed origin http://127.0.0.1:$allowed: $got"
[ "$got" = 'CORS-OK 200 {"w":0,"x":1,"y":0,"z":0} id=cors-browser-1' ] || { echo "expected the answer to be read" >&2; exit 1; }
got=$(page "$other")
say "from another origin http://127.0.0.1:$other: $got"
case $got in CORS-BLOCKED*) ;; *) echo "expected the browser to block the answer" >&2; exit 1 ;; esac
rm -rf "$site"
say "CORS: the allowed origin reads the answer, another origin is blocked"
