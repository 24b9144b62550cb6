"""The OpenAPI document a live `flexlab serve` serves (GET /api/openapi.json) is valid
OpenAPI 3.0, checked by a real validator: the jsonschema library (Debian package
python3-jsonschema) with the OpenAPI Initiative's own JSON Schema of OpenAPI 3.0.x
(Debian package openapi-specification: /usr/share/openapi-specification/schemas/v3.0/
schema.json; another copy with FLEXLAB_OAS30_SCHEMA). The JSON Schema cannot express
every rule of the specification, so the rules it leaves out that the document could
break are checked here too: every $ref resolves, path templates and path parameters
agree, parameters are unique per operation, security requirements name declared
schemes. Last, a few of the server's real answers are checked against the schemas
the document gives for them.

Environment: FLEXLAB_BIN, FLEXLAB_WEB, FLEXLAB_CONFIG (tests/clients/flexlab_server.py).
"""

import copy
import json
import time
import os
import re
import sys
import unittest
import urllib.error
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, HERE)
from flexlab_server import FlexLabServer  # noqa: E402

try:
    import jsonschema
except ImportError:  # a failure, not a skip: the project's setup installs it
    jsonschema = None

SCHEMA_FILE = os.environ.get("FLEXLAB_OAS30_SCHEMA",
                             "/usr/share/openapi-specification/schemas/v3.0/schema.json")
server = None
document = None


def setUpModule():
    global server, document
    server = FlexLabServer().start()
    with urllib.request.urlopen(server.url + "/api/openapi.json", timeout=10) as r:
        document = json.load(r)


def tearDownModule():
    if server:
        server.stop()


def validator():
    if jsonschema is None:
        raise AssertionError("the jsonschema library is missing: apt-get install python3-jsonschema")
    if not os.path.isfile(SCHEMA_FILE):
        raise AssertionError(f"no OpenAPI 3.0 JSON Schema at {SCHEMA_FILE}: apt-get install openapi-specification")
    with open(SCHEMA_FILE, encoding="utf-8") as f:
        schema = json.load(f)
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema, format_checker=cls.FORMAT_CHECKER)


def errors_of(v, doc):
    out = []
    for e in sorted(v.iter_errors(doc), key=lambda e: [str(p) for p in e.absolute_path]):
        where = "/" + "/".join(str(p) for p in e.absolute_path)
        out.append(f"{where}: {e.message[:300]}")
        if e.context:  # oneOf/anyOf: the branch with the fewest errors says what is wrong where
            branches = {}
            for sub in e.context:
                branches.setdefault(sub.schema_path[0], []).append(sub)
            for sub in min(branches.values(), key=len):
                inner = "/".join(str(p) for p in sub.relative_path)
                out.append(f"    closest branch ({e.validator} {sub.schema_path[0]}): {where.rstrip('/')}/{inner}: "
                           f"{sub.message[:200]}")
    return out


def pointer(doc, ref):
    node = doc
    for part in ref[2:].split("/") if ref != "#" else []:
        part = part.replace("~1", "/").replace("~0", "~")
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def walk(node, path=""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield path, k, v
            yield from walk(v, f"{path}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from walk(v, f"{path}/{i}")


def as_json_schema(node):
    """An OpenAPI 3.0 Schema Object tree as draft-4 JSON Schema: `nullable: true`
    becomes a "null" type (the one keyword of the dialect that changes validation)."""
    if isinstance(node, list):
        return [as_json_schema(v) for v in node]
    if not isinstance(node, dict):
        return node
    out = {k: as_json_schema(v) for k, v in node.items()}
    if out.pop("nullable", False) is True and isinstance(out.get("type"), str):
        out["type"] = [out["type"], "null"]
    return out


def escape(segment):
    return segment.replace("~", "~0").replace("/", "~1")


class OpenApiDocument(unittest.TestCase):
    def test_is_valid_openapi_3_0(self):
        self.assertRegex(document.get("openapi", ""), r"^3\.0\.\d+$")
        errs = errors_of(validator(), document)
        self.assertEqual(errs, [], "the served OpenAPI document is not valid OpenAPI 3.0:\n" + "\n".join(errs))

    def test_validator_refuses_broken_copies(self):
        # The validator reaches deep into the document, not only its top level.
        v = validator()
        first_path = next(iter(document["paths"]))
        broken = []
        d = copy.deepcopy(document)
        del d["info"]
        broken.append(("no info", d))
        d = copy.deepcopy(document)
        d["paths"]["/api/linearize"]["get"]["parameters"][0]["in"] = "body"  # OpenAPI 2's body parameter
        broken.append(("a body parameter", d))
        d = copy.deepcopy(document)
        d["paths"][first_path]["get"]["responses"]["20"] = {"description": "not a status code"}
        broken.append(("response code 20", d))
        d = copy.deepcopy(document)
        del d["paths"]["/api/sessions"]["post"]["responses"]["201"]["description"]
        broken.append(("a response without description", d))
        d = copy.deepcopy(document)
        d["components"]["schemas"]["Error"]["type"] = 7
        broken.append(("a schema type that is a number", d))
        d = copy.deepcopy(document)
        d["paths"]["no-slash"] = d["paths"][first_path]
        broken.append(("a path not starting with /", d))
        for what, doc in broken:
            with self.subTest(what):
                self.assertTrue(errors_of(v, doc), what + " passed the validator")

    def test_rules_the_json_schema_leaves_out(self):
        problems = []
        for path, key, value in walk(document):
            if key == "$ref":
                try:
                    self.assertTrue(value.startswith("#/"))
                    pointer(document, value)
                except (AssertionError, KeyError, IndexError, ValueError):
                    problems.append(f"{path}/$ref: {value!r} does not resolve in the document")
        schemes = document.get("components", {}).get("securitySchemes", {})
        methods = {"get", "put", "post", "delete", "options", "head", "patch", "trace"}
        templates = {}
        for route, item in document["paths"].items():
            names = re.findall(r"{([^}/]+)}", route)
            shape = re.sub(r"{[^}/]+}", "{}", route)
            if shape in templates:
                problems.append(f"/paths/{escape(route)}: the same template as {templates[shape]}")
            templates[shape] = route
            for method, op in item.items():
                if method not in methods:
                    continue
                where = f"/paths/{escape(route)}/{method}"
                params = item.get("parameters", []) + op.get("parameters", [])
                params = [pointer(document, p["$ref"]) if "$ref" in p else p for p in params]
                keys = [(p["name"], p["in"]) for p in params]
                if len(keys) != len(set(keys)):
                    problems.append(f"{where}/parameters: a parameter given twice: {keys}")
                in_path = sorted(p["name"] for p in params if p["in"] == "path")
                if in_path != sorted(names):
                    problems.append(f"{where}/parameters: path parameters {in_path} but the template has {names}")
                for p in params:
                    if p["in"] == "path" and p.get("required") is not True:
                        problems.append(f"{where}/parameters: path parameter {p['name']} must be required: true")
                for i, req in enumerate(op.get("security", document.get("security", []))):
                    for name in req:
                        if name not in schemes:
                            problems.append(f"{where}/security/{i}: no security scheme {name!r}")
                if not any(code.startswith("2") or code == "default" for code in op["responses"]):
                    problems.append(f"{where}/responses: no success response")
        self.assertEqual(problems, [], "\n".join(problems))


class AnswersMatchTheDocument(unittest.TestCase):
    """A few real answers against the schemas the document gives for them."""

    def check(self, instance, ref):
        schema = as_json_schema(document)
        schema["$ref"] = ref  # resolved against the converted document itself
        errs = errors_of(jsonschema.Draft4Validator(schema), instance)
        self.assertEqual(errs, [], f"an answer does not match {ref}:\n" + "\n".join(errs))

    def call(self, method, path, body=None, key=None):
        headers = {"Content-Type": "application/json"}
        if key:
            headers["X-Control-Key"] = key
        req = urllib.request.Request(server.url + path, method=method, headers=headers,
                                     data=None if body is None else json.dumps(body).encode())
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                return r.status, json.load(r)
        except urllib.error.HTTPError as e:
            return e.code, json.load(e)

    def test_a_session_s_answers(self):
        validator()  # the same library and schema file are needed here
        create = {"preset": "live_lshape", "speed": 1}
        self.check(create, "#/components/schemas/SessionCreate")
        status, created = self.call("POST", "/api/sessions", create)
        self.assertEqual(status, 201, created)
        sid, key = created["id"], created["control_key"]
        try:
            self.check(created, "#/paths/~1api~1sessions/post/responses/201/content/application~1json/schema")
            status, st = self.call("GET", f"/api/sessions/{sid}")
            self.assertEqual(status, 200)
            self.check(st, "#/paths/~1api~1sessions~1{id}/get/responses/200/content/application~1json/schema")
            command = {"id": 1, "cmd": "set_reference", "value": 1.6, "ramp": 0.5}
            self.check(command, "#/components/schemas/Command")
            status, ack = self.call("POST", f"/api/sessions/{sid}/commands", command, key)
            self.assertEqual(status, 200, ack)
            self.check(ack, "#/components/schemas/Ack")
            status, err = self.call("POST", f"/api/sessions/{sid}/commands", {"cmd": "set_reference"}, key)
            self.assertEqual((status, err["field"]), (400, "value"))
            self.check(err, "#/components/schemas/Error")
            status, err = self.call("GET", "/api/sessions/s0000000000")
            self.assertEqual((status, err["field"]), (404, "id"))
            self.check(err, "#/components/schemas/Error")
            # A lab sheet attached by command, as the document lists it.
            command = {"cmd": "lab", "name": "lqr_weights"}
            self.check(command, "#/components/schemas/Command")
            status, ack = self.call("POST", f"/api/sessions/{sid}/commands", command, key)
            self.assertEqual(status, 200, ack)
            self.check(ack, "#/components/schemas/Ack")
            # A preset's run label with '+' (fig4_7's "L+20_nonlinear"), in a command and a create.
            command = {"cmd": "preset", "name": "fig4_7_mpc_length", "run": "L+20_nonlinear"}
            self.check(command, "#/components/schemas/Command")
            status, ack = self.call("POST", f"/api/sessions/{sid}/commands", command, key)
            self.assertEqual(status, 200, ack)
            self.check({"preset": "pid_shaped_step", "run": "shaped_E+20_nonlinear"}, "#/components/schemas/SessionCreate")
            # An MPC's telemetry: NaN cells (periods it did not solve) arrive as null.
            deadline = time.monotonic() + 10
            while True:
                status, tel = self.call("GET", f"/api/sessions/{sid}/telemetry")
                self.assertEqual(status, 200)
                if tel["rows"] and any(v is None for row in tel["rows"] for v in row):
                    break
                self.assertLess(time.monotonic(), deadline, "no null cell in the MPC session's telemetry")
                time.sleep(0.2)
            self.check(tel, "#/components/schemas/Telemetry")
            status, st = self.call("GET", f"/api/sessions/{sid}")
            self.check(st, "#/paths/~1api~1sessions~1{id}/get/responses/200/content/application~1json/schema")
        finally:
            self.call("DELETE", f"/api/sessions/{sid}", key=key)


if __name__ == "__main__":
    unittest.main()
