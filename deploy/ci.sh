#!/usr/bin/env bash
# The deployment checks, for .ci/run (issue 17): lint the Containerfiles (hadolint), validate the
# Kubernetes manifests offline (kubernetes-validate, strict, against Kubernetes 1.37), the static
# binary and its FROM scratch image (deploy/static-image.sh: a full release build of its own, the
# longest step), then the nginx scale-out test (deploy/scale-out.sh, about 90 s) on that same
# static binary, so that no second release build is needed.
# Installs what it needs: Debian's nginx, wrk and podman, and a venv from deploy/requirements.txt.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
VENV=${DEPLOY_VENV:-$ROOT/target/deploy-venv}
export DEPLOY_VENV=$VENV
t0=$SECONDS
step() { printf '\n== %s (%d s so far)\n' "$*" $((SECONDS - t0)); }

step "Debian packages: nginx, wrk, podman"
missing=()
for p in nginx wrk podman; do command -v "$p" >/dev/null || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
    apt-get update -q >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
fi

step "Python venv ($VENV)"
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/pip" install --quiet --disable-pip-version-check -r deploy/requirements.txt

step "hadolint deploy/Containerfile deploy/Containerfile.scratch"
"$VENV/bin/hadolint" deploy/Containerfile deploy/Containerfile.scratch

step "kubernetes-validate deploy/kubernetes (Kubernetes 1.37, strict)"
"$VENV/bin/kubernetes-validate" --strict --kubernetes-version 1.37.0 \
    deploy/kubernetes/{deployment,service,hpa,pdb}.yaml

step "static binary and FROM scratch image"
bash deploy/static-image.sh

step "scale-out: three instances behind nginx"
VERSOR_BIN=${STATIC_TARGET_DIR:-$ROOT/target/static}/x86_64-unknown-linux-gnu/release/versor \
    bash deploy/scale-out.sh
step "done"
