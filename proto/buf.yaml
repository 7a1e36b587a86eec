# buf configuration (v2) for versor's protos. Run: npx --prefix clients/node buf lint proto
version: v2
modules:
  - path: .
lint:
  use:
    - STANDARD
breaking:
  use:
    - FILE
