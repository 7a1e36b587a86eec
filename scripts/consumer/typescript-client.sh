#!/usr/bin/env bash
# openapi-typescript (npm) generates types from the served document, `tsc --strict` compiles
# them with clients/typescript/src/calls.test.ts, and node --test calls multiply, from_matrix
# and convert through openapi-fetch against the real server.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
start_server
cd clients/typescript
npm ci --no-audit --no-fund --loglevel=error
say "openapi-typescript $(node -p 'require("openapi-typescript/package.json").version')"
rm -rf generated dist
VERSOR_OPENAPI_URL=$HTTP_URL/openapi.json npm run --silent generate
say "$(node_modules/.bin/tsc --version) --strict"
node_modules/.bin/tsc -p tsconfig.json --strict
echo "tsc: compiled with no error"
say "node --test (openapi-fetch $(node -p 'require("openapi-fetch/package.json").version'))"
npm test --silent
