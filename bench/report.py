#!/usr/bin/env python3
"""Reads the outputs of bench/compare.sh (divan's tree, scipy_bench.py, http_e2e.py) from a
directory and prints the tables of docs/performance.md: ns per rotation and the ratios."""

import re
import sys
from collections import defaultdict

UNIT = {"ns": 1.0, "µs": 1e3, "us": 1e3, "ms": 1e6, "s": 1e9}
FLOOR = {"matrix_to_quaternion": "read9_write4", "quaternion_to_matrix": "read4_write9",
         "euler_zyx_to_quaternion": "read3_write4", "quaternion_to_euler_zyx": "read4_write3",
         "rotate_vectors": "read7_write3"}


def parse_divan(text):
    """{(group, bench, n): median ns per item}."""
    out = {}
    path = []
    for line in text.splitlines():
        m = re.match(r"^([│ ]*)[├╰]─ (\S+)(.*)$", line)
        if not m:
            continue
        depth = len(m.group(1)) // 3
        name, rest = m.group(2), m.group(3)
        path = path[:depth] + [name]
        cols = [c.strip() for c in rest.split("│")]
        if len(cols) >= 3 and cols[0] and name.isdigit():
            val, unit = cols[2].split()
            n = int(name)
            out[(path[0], path[1], n)] = float(val) * UNIT[unit] / n
    return out


def main():
    d = sys.argv[1]
    divan = parse_divan(open(f"{d}/divan.txt", encoding="utf-8").read())
    scipy = {}
    for line in open(f"{d}/scipy.txt"):
        _, name, n, ns = line.split()
        scipy[(name, int(n))] = float(ns)
    print("## Core, ns per rotation (median), one thread; floor = the data-movement loop; "
          "ratios > 1 mean versor is slower than the floor / faster than scipy")
    print()
    print("| conversion | N | versor | floor | versor / floor | scipy | scipy / versor |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, fl in FLOOR.items():
        for (g, b, n), ns in sorted(divan.items(), key=lambda kv: kv[0][2]):
            if g != "core_seq" or b != name:
                continue
            f = divan.get(("floor", fl, n))
            s = scipy.get((name, n))
            fr = f"{ns / f:.2f}×" if f else "–"
            sr = f"{s / ns:.1f}×" if s else "–"
            print(f"| {name} | {n:.0e} | {ns:.2f} | {f:.2f} ({fl}) | {fr} | "
                  f"{s:.1f} | {sr} |" if f and s else f"| {name} | {n:.0e} | {ns:.2f} | – | {fr} | – | {sr} |")
    try:
        ratio = open(f"{d}/ratio.txt", encoding="utf-8").read().strip()
    except FileNotFoundError:
        ratio = ""
    if ratio:
        print()
        print("## The floor ratios interleaved (benches/ratio.rs: kernel and floor alternate, "
              "min / median ns per rotation, ratio of the medians)")
        print()
        print("```")
        print(ratio)
        print("```")
    av = [(n, ns) for (name, n), ns in scipy.items() if name == "matrix_to_quaternion_assume_valid"]
    if av:
        print()
        print("scipy from_matrix(assume_valid=True).as_quat(): " +
              ", ".join(f"N={n:.0e}: {ns:.1f} ns" for n, ns in sorted(av)))
    try:
        peers = [line.split()[1:] for line in open(f"{d}/peers.txt") if line.startswith("peer")]
    except FileNotFoundError:
        peers = []
    if peers:
        table = defaultdict(dict)
        for lib, conv, n, ns in peers:
            table[(conv, int(n))][lib] = float(ns)
        print()
        print("## versor beside nalgebra and glam (one process, one thread, ns per rotation; "
              "versor validates, the peers do not)")
        print()
        print("| conversion | N | versor | nalgebra | glam | nalgebra / versor | glam / versor |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for (conv, n), libs in sorted(table.items()):
            v, na, gl = libs.get("versor"), libs.get("nalgebra"), libs.get("glam")
            print(f"| {conv} | {n:.0e} | {v:.2f} | {na:.2f} | {gl:.2f} | {na / v:.2f}× | "
                  f"{gl / v:.2f}× |")
    print()
    print("## Both cores (rayon), ns per rotation, and the speed-up over one thread")
    print()
    print("| conversion | N | 1 thread | 2 threads | speed-up |")
    print("|---|---:|---:|---:|---:|")
    for (g, b, n), ns in sorted(divan.items()):
        if g != "core_par":
            continue
        one = divan.get(("core_seq", b, n))
        print(f"| {b} | {n} | {one:.2f} | {ns:.2f} | {one / ns:.2f}× |" if one else
              f"| {b} | {n} | – | {ns:.2f} | – |")
    try:
        e2e = [line.split() for line in open(f"{d}/e2e.txt") if line.startswith("e2e")]
        notes = [line.strip() for line in open(f"{d}/e2e.txt") if line.startswith("#")]
    except FileNotFoundError:
        e2e, notes = [], []
    print()
    print("## End to end, rotations per second")
    print()
    print("| path | N | rotations/s |")
    print("|---|---:|---:|")
    for _, name, n, rate in e2e:
        print(f"| {name} | {int(n):.0e} | {float(rate):.3g} |")
    for n in notes:
        print(n)


if __name__ == "__main__":
    main()
