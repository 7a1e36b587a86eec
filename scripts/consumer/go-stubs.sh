#!/usr/bin/env bash
# Go stubs from proto/ with the system protoc, as a Go user would make them: Debian's
# protobuf-compiler, golang-goprotobuf-dev (protoc-gen-go) and protoc-gen-go-grpc, with no M
# flags (go_package is in the proto), then `go vet` in GOPATH mode against Debian's Go
# packages (golang-google-protobuf-dev, golang-google-grpc-dev): the Go module proxy is not
# used. The system protoc is for this check only; the build compiles proto/ with protox.
# Then the client scripts/consumer/go/main.go, built the same way, calls a real `versor serve`
# (Multiply and Convert checked against vectors/lecture.json, the bytes twin data_le against the
# packed doubles, an ErrorInfo): compiling is not enough, Debian's golang-google-grpc-dev as apt
# resolves it brings golang/protobuf 1.3 (golang-github-golang-protobuf-1-3-dev), which builds
# and then panics on the first answer; .ci/run installs golang-github-golang-protobuf-1-5-dev.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
for tool in protoc protoc-gen-go protoc-gen-go-grpc go; do
    command -v "$tool" >/dev/null || { echo "$tool is missing (see .ci/run's apt-get step)" >&2; exit 1; }
done
GOWORK_DIR=$OUT/go
rm -rf "$GOWORK_DIR"
mkdir -p "$GOWORK_DIR/src"
say "$(protoc --version), $(protoc-gen-go --version 2>&1), $(protoc-gen-go-grpc --version 2>&1), $(go version)"
# The default paths=import puts the files under their go_package import path.
protoc -Iproto --go_out="$GOWORK_DIR/src" --go-grpc_out="$GOWORK_DIR/src" proto/versor/v1/versor.proto
pkg=versor.example/gen/go/versor/v1
ls -l "$GOWORK_DIR/src/$pkg"
say "go vet $pkg (GOPATH mode, GOPATH=$GOWORK_DIR:/usr/share/gocode)"
GO111MODULE=off GOPATH="$GOWORK_DIR:/usr/share/gocode" GOFLAGS=-mod= GOCACHE="$GOWORK_DIR/cache" \
    GOPROXY=off go vet "$pkg"
GO111MODULE=off GOPATH="$GOWORK_DIR:/usr/share/gocode" GOCACHE="$GOWORK_DIR/cache" GOPROXY=off \
    go build -o /dev/null "$pkg"
echo "Go stubs generated without M flags; go vet and go build passed"

say "Debian's Go packages used"
dpkg-query -W -f '${Package} ${Version}\n' golang-go golang-google-protobuf-dev golang-google-grpc-dev \
    golang-google-genproto-dev 'golang-github-golang-protobuf-*' 2>/dev/null | awk 'NF == 2'
say "go vet and go build scripts/consumer/go (the client, GOPATH mode)"
client=$GOWORK_DIR/bin/versor-go-check
mkdir -p "$GOWORK_DIR/bin"
GO111MODULE=off GOPATH="$GOWORK_DIR:/usr/share/gocode" GOCACHE="$GOWORK_DIR/cache" GOPROXY=off \
    go vet scripts/consumer/go/main.go
GO111MODULE=off GOPATH="$GOWORK_DIR:/usr/share/gocode" GOCACHE="$GOWORK_DIR/cache" GOPROXY=off \
    go build -o "$client" scripts/consumer/go/main.go
start_server
say "the Go client against versor serve on $GRPC_TARGET"
"$client" "$GRPC_TARGET" vectors/lecture.json
