#!/usr/bin/env python3
"""Long forms of the connection tests of issue 14 against the release binary, on loopback.

Runs each scenario against a fresh `versor serve` and prints one line of figures per scenario:

  idle       2,000 idle keep-alive connections and 200 sending a header byte every 2 s:
             how many are still open after the idle / header timeouts (target: none).
  fd         3,100 idle sockets under `ulimit -n 3000`: /healthz latency (target: answered).
  halfsent   a half-sent request, then SIGTERM: time to exit (target: <= drain timeout + 1 s).
  drain      64 keep-alive clients in a request loop, SIGTERM under load: requests sent
             against answers received (target: 0 lost).

Only the standard library; the clients raise their own open-file limit to the hard one.
Usage: python3 scripts/soak/connections.py [--bin target/release/versor] [scenario ...]
"""

import argparse
import http.client
import json
import os
import resource
import signal
import socket
import statistics
import subprocess
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def raise_nofile():
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft < hard:
        resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))


class Server:
    def __init__(self, binary, args=(), ulimit=None):
        cmd = [binary, "serve", "--http-addr", "127.0.0.1:0", "--grpc-addr", "127.0.0.1:0",
               "--log-json", *args]
        if ulimit:
            cmd = ["sh", "-c", f'ulimit -n {ulimit}; exec "$0" "$@"', *cmd]
        self.proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                     text=True, env={**os.environ, "RUST_LOG": "info"})
        self.lines = []
        self.addr = None
        ready = threading.Event()

        def read():
            for line in self.proc.stderr:
                self.lines.append(line)
                try:
                    fields = json.loads(line).get("fields", {})
                except ValueError:
                    continue
                if fields.get("message", "").startswith("HTTP") and "addr" in fields:
                    host, port = fields["addr"].rsplit(":", 1)
                    self.addr = (host, int(port))
                    ready.set()

        threading.Thread(target=read, daemon=True).start()
        if not ready.wait(30):
            self.proc.kill()
            raise SystemExit("versor did not start:\n" + "".join(self.lines))

    def term(self):
        self.proc.send_signal(signal.SIGTERM)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(40)
            except subprocess.TimeoutExpired:
                self.proc.kill()


def open_count(socks):
    """How many of `socks` the server has not closed (non-blocking peek)."""
    n = 0
    for s in socks:
        s.setblocking(False)
        try:
            data = s.recv(65536)
            while data:
                data = s.recv(65536)
            # b"" — closed by the peer.
        except BlockingIOError:
            n += 1
        except OSError:
            pass
    return n


def healthz(addr, timeout=5.0):
    start = time.monotonic()
    try:
        conn = http.client.HTTPConnection(*addr, timeout=timeout)
        conn.request("GET", "/healthz")
        ok = conn.getresponse().status == 200
        conn.close()
    except OSError:
        ok = False
    return ok, time.monotonic() - start


def scenario_idle(binary):
    server = Server(binary, ["--idle-timeout-secs", "10", "--header-read-timeout-secs", "10"])
    try:
        idle = []
        for _ in range(2000):
            s = socket.create_connection(server.addr)
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
            idle.append(s)
        slow = [socket.create_connection(server.addr) for _ in range(200)]
        for s in slow:
            s.sendall(b"POST /v1/multiply HTTP/1.1\r\n")
        start = time.monotonic()
        while time.monotonic() - start < 16:
            for s in slow:
                try:
                    s.sendall(b"X")
                except OSError:
                    pass
            time.sleep(2)
        left_idle, left_slow = open_count(idle), open_count(slow)
        ok, latency = healthz(server.addr)
        print(f"idle: after 16 s, {left_idle} of 2000 idle and {left_slow} of 200 slow-header "
              f"connections still open (idle and header timeouts 10 s); /healthz ok={ok} "
              f"{latency * 1000:.1f} ms")
        for s in idle + slow:
            s.close()
    finally:
        server.stop()


def scenario_fd(binary):
    server = Server(binary, [], ulimit=3000)
    try:
        lowered = [l for l in server.lines if "max-connections" in l]
        socks = []
        for _ in range(3100):
            s = socket.create_connection(server.addr)
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
            socks.append(s)
        time.sleep(1)
        probes = [healthz(server.addr) for _ in range(20)]
        lat = [p[1] * 1000 for p in probes]
        answered = sum(p[0] for p in probes)
        print(f"fd: 3100 idle sockets under ulimit -n 3000: /healthz answered {answered}/20, "
              f"median {statistics.median(lat):.1f} ms, max {max(lat):.1f} ms; "
              f"log: {json.loads(lowered[0])['fields']['message'] if lowered else '-'}")
        for s in socks:
            s.close()
    finally:
        server.stop()


def scenario_halfsent(binary):
    server = Server(binary, [])
    try:
        s = socket.create_connection(server.addr)
        s.sendall(b"POST /v1/multiply HTTP/1.1\r\nHost: x\r\n")
        time.sleep(0.5)
        start = time.monotonic()
        server.term()
        code = server.proc.wait(60)
        took = time.monotonic() - start
        print(f"halfsent: exit {code} {took:.2f} s after SIGTERM with a half-sent request "
              f"open (drain timeout 25 s, target <= 26 s)")
        s.close()
    finally:
        server.stop()


def scenario_drain(binary, clients=64, before=3.0):
    server = Server(binary, [])
    body = json.dumps({"a": {"w": 1, "x": 0, "y": 0, "z": 0},
                       "b": {"w": 0, "x": 1, "y": 0, "z": 0}})
    totals = {"sent": 0, "answered": 0, "closes": 0, "lost": 0, "errors": []}
    lock = threading.Lock()

    def client():
        sent = answered = closes = lost = 0
        errors = []
        conn = None
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline:
            if conn is None:
                conn = http.client.HTTPConnection(*server.addr, timeout=30)
                try:
                    conn.connect()
                except OSError:
                    break  # refused: the server is gone, nothing was sent
            try:
                conn.request("POST", "/v1/multiply", body,
                             {"Content-Type": "application/json"})
            except OSError as e:
                sent += 1
                lost += 1
                errors.append(repr(e))
                break
            sent += 1
            try:
                resp = conn.getresponse()
                resp.read()
                answered += resp.status == 200
                if resp.getheader("connection", "").lower() == "close":
                    closes += 1
                    conn.close()
                    conn = None
            except (OSError, http.client.HTTPException) as e:
                lost += 1
                errors.append(repr(e))
                break
        with lock:
            totals["sent"] += sent
            totals["answered"] += answered
            totals["closes"] += closes
            totals["lost"] += lost
            totals["errors"] += errors[:3]

    threads = [threading.Thread(target=client) for _ in range(clients)]
    for t in threads:
        t.start()
    time.sleep(before)
    start = time.monotonic()
    server.term()
    for t in threads:
        t.join()
    code = server.proc.wait(60)
    took = time.monotonic() - start
    print(f"drain: {clients} keep-alive clients, SIGTERM after {before:.0f} s: "
          f"{totals['sent']} sent, {totals['answered']} answered, {totals['lost']} lost, "
          f"{totals['closes']} answers with Connection: close; exit {code} after {took:.2f} s"
          + (f"; errors {totals['errors'][:5]}" if totals["errors"] else ""))
    server.stop()


SCENARIOS = {"idle": scenario_idle, "fd": scenario_fd, "halfsent": scenario_halfsent,
             "drain": scenario_drain}


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", default=os.path.join(ROOT, "target/release/versor"))
    parser.add_argument("scenarios", nargs="*", help=", ".join(SCENARIOS) + " (default: all)")
    args = parser.parse_args()
    unknown = [s for s in args.scenarios if s not in SCENARIOS]
    if unknown:
        parser.error(f"unknown scenario {unknown}; choose from {list(SCENARIOS)}")
    raise_nofile()
    for name in args.scenarios or SCENARIOS:
        SCENARIOS[name](args.bin)


if __name__ == "__main__":
    main()
