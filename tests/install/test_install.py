#!/usr/bin/env python3
"""`cmake --install` into a temporary prefix, then the installed programs as a user runs them.

Checks that the installed `flexlab` finds its data beside itself (model/data_dirs.h):
an experiment and a page that exist only in the installed copy are found by `flexlab run`
and served by `flexlab serve`, started from another directory with no --config-dir, no
--web and no FLEXLAB_* variables; that every module the dashboard imports is served from
the prefix; that flexlab-rig runs; and that the .deb (CPack) holds the same files and
depends on the Debian libraries the binaries link.

Usage: test_install.py BUILD_DIR
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import urllib.error
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "clients"))
from flexlab_server import FlexLabServer  # noqa: E402

BUILD = os.path.abspath(sys.argv[1])
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def fetch(url):
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def main():
    tmp = tempfile.mkdtemp(prefix="flexlab-install-")
    env = {k: v for k, v in os.environ.items() if not k.startswith("FLEXLAB_")}
    server = None
    try:
        prefix = os.path.join(tmp, "prefix")
        subprocess.run(["cmake", "--install", BUILD, "--prefix", prefix], check=True, stdout=subprocess.DEVNULL)
        share = os.path.join(prefix, "share", "flexlab")
        for rel in ["bin/flexlab", "bin/flexlab-rig", "share/flexlab/config/experiments/live_lshape.json",
                    "share/flexlab/config/mechanisms/lshape.json", "share/flexlab/web/index.html",
                    "share/flexlab/web/node_modules/three/LICENSE", "share/flexlab/clients/python/flexlab_client.py",
                    "share/flexlab/deploy/flexlab.service", "share/doc/flexlab/README.md"]:
            check(os.path.isfile(os.path.join(prefix, rel)), f"installed {rel}")
        check(not os.path.exists(os.path.join(share, "web", "node_modules", "playwright-core")),
              "the browser tests' playwright-core is not installed")

        # Data only the installed copy has: the installed programs must find it there.
        exp = json.load(open(os.path.join(share, "config", "experiments", "fig3_2_lqr_step.json")))
        exp["name"] = "installed_only"
        exp["scenario"]["duration"] = 0.2
        exp["plants"] = ["linear"]
        with open(os.path.join(share, "config", "experiments", "installed_only.json"), "w") as f:
            json.dump(exp, f)
        with open(os.path.join(share, "web", "installed_only.html"), "w") as f:
            f.write("<!doctype html><title>installed</title>\n")

        flexlab = os.path.join(prefix, "bin", "flexlab")
        work = os.path.join(tmp, "elsewhere")
        os.makedirs(work)
        r = subprocess.run([flexlab, "run", "installed_only", "--out", "out"], cwd=work, env=env,
                           capture_output=True, text=True, timeout=120)
        check(r.returncode == 0, f"the installed flexlab runs an experiment of its own config/ (rc {r.returncode}: {r.stderr.strip()[:300]})")
        summary = os.path.join(work, "out", "installed_only_summary.json")
        check(os.path.isfile(summary), "… and writes its summary")
        r = subprocess.run([flexlab, "modes", "--mechanism", "lshape", "--q", "90", "--count", "4"], cwd=work, env=env,
                           capture_output=True, text=True, timeout=60)
        omegas = [m["frequency_rad_s"] for m in json.loads(r.stdout)["modes"]] if r.returncode == 0 else []
        check(omegas and abs(omegas[0] - 4.70) < 0.01 and any(abs(w - 68.3) < 0.1 for w in omegas),
              f"the installed flexlab finds its mechanisms (modes {omegas} rad/s; docs/model.md: 4.70, 68.3)")
        built = subprocess.run([os.path.join(BUILD, "server", "flexlab"), "run", "installed_only", "--out", "out2"],
                               cwd=work, env=env, capture_output=True, text=True, timeout=60)
        check(built.returncode != 0, "the build tree's flexlab does not see the installed config/ (the lookup is relative)")

        rig = subprocess.run([os.path.join(prefix, "bin", "flexlab-rig"), "--help"], env=env, capture_output=True,
                             text=True, timeout=30)
        check(rig.returncode == 0 and "--experiment" in rig.stdout + rig.stderr, "the installed flexlab-rig runs")

        server = FlexLabServer(bin=flexlab, data_options=False, env=env, cwd="/").start()
        base = server.url
        status, body = fetch(base + "/api/experiments")
        names = [e["name"] for e in json.loads(body)] if status == 200 else []
        check("installed_only" in names and "live_lshape" in names, "flexlab serve lists the installed experiments")
        status, body = fetch(base + "/installed_only.html")
        check(status == 200 and b"installed" in body, "flexlab serve serves the installed web/")
        # Every module the page loads, from the prefix: index.html's scripts and styles, and the imports, recursively.
        status, index = fetch(base + "/")
        check(status == 200 and b"<html" in index.lower(), "GET / is the dashboard")
        todo = ["/" + p.lstrip("/") for p in re.findall(r'(?:src|href)="([^"]+\.(?:js|css))"', index.decode())]
        seen = set()
        while todo:
            path = todo.pop()
            if path in seen:
                continue
            seen.add(path)
            status, text = fetch(base + path)
            check(status == 200, f"GET {path}")
            if path.endswith(".js") and status == 200:
                for spec in re.findall(r'(?:import|export)[^"\';]*?from\s*["\']([^"\']+)["\']|import\s*["\']([^"\']+)["\']',
                                       text.decode(errors="replace")):
                    target = spec[0] or spec[1]
                    todo.append(os.path.normpath(os.path.join(os.path.dirname(path), target))
                                if not target.startswith("/") else target)
        check(len(seen) > 10 and "/node_modules/three/build/three.core.js" in seen,
              f"the page's module graph is served ({len(seen)} files, three.core.js among them)")

        # The .deb of the same install.
        deb_dir = os.path.join(tmp, "deb")
        subprocess.run(["cpack", "-G", "DEB", "-B", deb_dir, "--config", os.path.join(BUILD, "CPackConfig.cmake")],
                       check=True, stdout=subprocess.DEVNULL)
        debs = [f for f in os.listdir(deb_dir) if f.endswith(".deb")]
        check(len(debs) == 1, f"cpack made one .deb ({debs})")
        if debs:
            deb = os.path.join(deb_dir, debs[0])
            listing = subprocess.run(["dpkg-deb", "-c", deb], capture_output=True, text=True, check=True).stdout
            for rel in ["./usr/bin/flexlab", "./usr/bin/flexlab-rig", "./usr/share/flexlab/web/index.html",
                        "./usr/share/flexlab/config/experiments/live_lshape.json"]:
                check(rel in listing, f".deb holds {rel}")
            depends = subprocess.run(["dpkg-deb", "-f", deb, "Depends"], capture_output=True, text=True, check=True).stdout
            for lib in ["libsodium", "libsundials-cvode", "libslicot", "libstdc++"]:
                check(lib in depends, f".deb depends on {lib} ({depends.strip()[:200]})")
    finally:
        if server:
            server.stop()
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"test_install: {len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
