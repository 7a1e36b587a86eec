#!/usr/bin/env bash
# A real scrape of /metrics, after traffic of every kind on both doors (the corpus through
# `versor conformance`, which includes error cases, and a shed request), checked by
# `promtool check metrics` (Debian's prometheus package). About 5 s with the release binary.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
command -v promtool >/dev/null || { echo "promtool is missing: apt-get install prometheus" >&2; exit 1; }
start_versor
"$VERSOR_BIN" conformance --http "$HTTP_URL" --grpc "$GRPC_TARGET" >"$OUT/conformance.txt"
curl -sS -o /dev/null "$HTTP_URL/no/such/route"
curl -fsS "$HTTP_URL/metrics" >"$OUT/metrics.txt"
say "$(grep -c '^versor_' "$OUT/metrics.txt") samples; promtool check metrics:"
promtool check metrics <"$OUT/metrics.txt"
# The scrape must have counted both doors' answers, good and bad.
for want in 'door="http".*code="ok"' 'door="grpc".*code="ok"' 'door="http".*code="invalid_quaternion"' \
            'door="grpc".*code="invalid_quaternion"' '^versor_build_info{'; do
    grep -Eq "$want" "$OUT/metrics.txt" || { echo "the scrape lacks $want" >&2; exit 1; }
done
say "promtool: the exposition passes"
