"""Checks versor's OpenAPI document as tools read it (scripts/consumer/openapi-lint.sh).

- The served /openapi.json and the committed openapi.yaml, read with PyYAML (YAML 1.1, as most
  Python tooling reads YAML), are the same data: a float written so that YAML 1.1 takes it for
  a string (`1e-8`) would differ.
- Both validate with openapi-spec-validator.
- Every example of a valid corpus vector (request and 200 answer) validates against its schema
  (JSON Schema 2020-12, the dialect of OpenAPI 3.1), and the first request example of every
  operation is a valid vector. (The invalid vectors' examples break the schema on purpose.)
- info has a title, a license and a link to the conventions that resolves on the server; there
  is a servers entry.
"""

import glob
import json
import os
import sys
import urllib.request

import jsonschema
import yaml
from openapi_spec_validator import validate

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def get(url):
    with urllib.request.urlopen(url, timeout=30) as r:
        return r.status, r.read()


def main():
    base = os.environ["VERSOR_HTTP_URL"]
    served = json.loads(get(f"{base}/openapi.json")[1])
    committed = yaml.safe_load(open(os.path.join(ROOT, "openapi.yaml")))
    served_yaml = yaml.safe_load(get(f"{base}/openapi.yaml")[1])
    problems = []
    if committed != served:
        problems.append("openapi.yaml read by PyYAML differs from /openapi.json")
    if served_yaml != served:
        problems.append("/openapi.yaml read by PyYAML differs from /openapi.json")
    for name, doc in (("/openapi.json", served), ("openapi.yaml", committed)):
        validate(doc)
        print(f"openapi-spec-validator: {name} OK")

    valid_ids = set()
    for path in glob.glob(os.path.join(ROOT, "vectors", "*.json")):
        for t in json.load(open(path))["tests"]:
            if t["result"] == "valid":
                valid_ids.add(t["id"])

    def check(schema, value, where):
        wrapped = {"$ref": schema["$ref"], "components": served["components"]}
        errors = list(jsonschema.Draft202012Validator(wrapped).iter_errors(value))
        if errors:
            problems.append(f"{where}: {errors[0].message}")

    n_checked = 0
    for route, item in served["paths"].items():
        op = item["post"]
        req = op["requestBody"]["content"]["application/json"]
        names = list(req["examples"])
        if names[0].split(". ", 1)[1] not in valid_ids:
            problems.append(f"{route}: the first example {names[0]!r} is not a valid vector")
        for name, ex in req["examples"].items():
            if name.split(". ", 1)[1] in valid_ids:
                check(req["schema"], ex["value"], f"{route} request example {name}")
                n_checked += 1
        ok = op["responses"]["200"]["content"]["application/json"]
        for name, ex in ok.get("examples", {}).items():
            check(ok["schema"], ex["value"], f"{route} 200 example {name}")
            n_checked += 1
    print(f"{n_checked} examples of valid vectors match their schemas")

    info = served["info"]
    if not info.get("license", {}).get("identifier"):
        problems.append("info.license has no SPDX identifier")
    if not served.get("servers"):
        problems.append("no servers entry")
    link = served.get("externalDocs", {}).get("url", "")
    status, body = get(base + link) if link.startswith("/") else (0, b"")
    if status != 200 or b"versor conventions" not in body:
        problems.append(f"externalDocs {link!r} does not resolve to the conventions")
    else:
        print(f"externalDocs {link} resolves ({len(body)} bytes)")
    print(f"title {info['title']!r}, license {info['license']['identifier']!r}, "
          f"{len(served['paths'])} operations")
    for p in problems:
        print(f"FAIL {p}")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
