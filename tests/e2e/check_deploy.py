"""Static checks of the deployment files (issue 6), run by the e2e suite and on their own:
  /usr/bin/python3 tests/e2e/check_deploy.py
* deploy/k8s/*.yaml: YAML parses; every object has apiVersion/kind/metadata.name of a known
  kind; selectors match the pod template labels; every volumeMount names a volume; every
  ConfigMap volume names a ConfigMap defined here and subPaths exist in it; probes are httpGet
  on /healthz; the StatefulSet's claim templates cover its mounts; the ConfigMap's Fast DDS
  profile parses and has the same endpoint profiles as deploy/fastdds/modeshaper.xml.
* deploy/systemd/*.service: `systemd-analyze verify` in a scratch root holding the units, the
  distribution's units and stand-ins for the binaries (systemd is not PID 1 on the test host).
Prints one line per check; exits 1 on the first failure."""
import glob
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import yaml

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"
KINDS = {("v1", "ConfigMap"), ("v1", "Service"), ("apps/v1", "StatefulSet"), ("apps/v1", "Deployment")}


def fail(msg):
    raise AssertionError(msg)


def endpoint_profiles(xml_text):
    root = ET.fromstring(xml_text.strip().encode())
    profiles = root.find(NS + "profiles")
    out = {}
    for el in list(profiles):
        tag = el.tag.replace(NS, "")
        if tag in ("data_writer", "data_reader"):
            # Canonical text: tags and stripped texts in document order.
            out[el.get("profile_name")] = [(e.tag.replace(NS, ""), (e.text or "").strip()) for e in el.iter()]
    return out


def check_pod(name, spec, labels, configmaps, claims=()):
    pod = spec["template"]["spec"]
    sel = spec["selector"]["matchLabels"]
    if any(labels.get(k) != v for k, v in sel.items()):
        fail(f"{name}: selector {sel} does not match template labels {labels}")
    volumes = {v["name"]: v for v in pod.get("volumes", [])}
    for c in pod["containers"]:
        if not c.get("image") or not c.get("command"):
            fail(f"{name}/{c['name']}: image and command are required")
        for m in c.get("volumeMounts", []):
            if m["name"] not in volumes and m["name"] not in claims:
                fail(f"{name}/{c['name']}: volumeMount {m['name']} names no volume or claim")
            v = volumes.get(m["name"], {})
            if "configMap" in v:
                cm = v["configMap"]["name"]
                if cm not in configmaps:
                    fail(f"{name}: ConfigMap {cm} is not defined in deploy/k8s")
                if "subPath" in m and m["subPath"] not in configmaps[cm]:
                    fail(f"{name}: ConfigMap {cm} has no key {m['subPath']}")
        for probe in ("livenessProbe", "readinessProbe", "startupProbe"):
            if probe in c and c[probe].get("httpGet", {}).get("path") != "/healthz":
                fail(f"{name}/{c['name']}: {probe} must be httpGet /healthz")
        if c.get("securityContext", {}).get("allowPrivilegeEscalation") is not False:
            fail(f"{name}/{c['name']}: allowPrivilegeEscalation must be false")
    return pod


def check_k8s():
    docs = []
    for path in sorted(glob.glob(os.path.join(ROOT, "deploy", "k8s", "*.yaml"))):
        with open(path) as f:
            for d in yaml.safe_load_all(f):
                if d is not None:
                    docs.append((os.path.basename(path), d))
    if not docs:
        fail("no manifests in deploy/k8s")
    for file, d in docs:
        if (d.get("apiVersion"), d.get("kind")) not in KINDS or not d.get("metadata", {}).get("name"):
            fail(f"{file}: unexpected object {d.get('apiVersion')}/{d.get('kind')} {d.get('metadata')}")
    configmaps = {d["metadata"]["name"]: d.get("data", {}) for _, d in docs if d["kind"] == "ConfigMap"}
    services = {d["metadata"]["name"]: d for _, d in docs if d["kind"] == "Service"}
    saw_sts = False
    for file, d in docs:
        name = f"{file}:{d['kind']}/{d['metadata']['name']}"
        spec = d.get("spec", {})
        if d["kind"] == "StatefulSet":
            saw_sts = True
            claims = [t["metadata"]["name"] for t in spec.get("volumeClaimTemplates", [])]
            if not claims:
                fail(f"{name}: a StatefulSet needs a volumeClaimTemplate for the job store")
            if spec.get("serviceName") not in services:
                fail(f"{name}: serviceName {spec.get('serviceName')} is not a Service here")
            pod = check_pod(name, spec, spec["template"]["metadata"]["labels"], configmaps, claims)
            c = pod["containers"][0]
            if not any(m["name"] in claims and m["mountPath"] == "/var/lib/modeshaper" for m in c["volumeMounts"]):
                fail(f"{name}: the store claim must be mounted at /var/lib/modeshaper")
            if "/var/lib/modeshaper/store.db" not in c.get("args", []):
                fail(f"{name}: --store must point into the claim")
            for probe in ("livenessProbe", "readinessProbe"):
                if probe not in c:
                    fail(f"{name}: {probe} missing")
        elif d["kind"] == "Deployment":
            check_pod(name, spec, spec["template"]["metadata"]["labels"], configmaps)
        elif d["kind"] == "Service":
            if not spec.get("selector"):
                fail(f"{name}: a Service needs a selector")
        print(f"ok   {name}")
    if not saw_sts:
        fail("no StatefulSet for modeshaperd")
    with open(os.path.join(ROOT, "deploy", "fastdds", "modeshaper.xml")) as f:
        reference = endpoint_profiles(f.read())
    for cm, data in configmaps.items():
        for key, text in data.items():
            if key.endswith(".xml"):
                got = endpoint_profiles(text)
                if got != reference:
                    diff = sorted(k for k in set(got) | set(reference) if got.get(k) != reference.get(k))
                    fail(f"ConfigMap {cm}/{key}: endpoint profiles differ from deploy/fastdds/modeshaper.xml: {diff}")
                print(f"ok   ConfigMap {cm}/{key}: same endpoint profiles as deploy/fastdds/modeshaper.xml")
            elif key.endswith(".toml"):
                import tomllib  # Python 3.11
                tomllib.loads(text)
                check_server_config(f"ConfigMap {cm}/{key}", text)


def check_server_config(name, text):
    """The server's own validation (`modeshaperd --check-config`), when the binary is there;
    else only the TOML parse."""
    server = os.environ.get("MODESHAPERD", os.path.join(ROOT, "target", "release", "modeshaperd"))
    if not os.access(server, os.X_OK):
        print(f"ok   {name}: TOML parses (no modeshaperd at {server} to check its fields)")
        return
    with tempfile.NamedTemporaryFile("w", suffix=".toml") as f:
        f.write(text)
        f.flush()
        env = {k: v for k, v in os.environ.items() if not k.startswith("MODESHAPERD_")}
        r = subprocess.run([server, "--check-config", "--config", f.name], capture_output=True, text=True, env=env, timeout=30)
    if r.returncode != 0:
        fail(f"{name}: modeshaperd rejects it: {r.stderr.strip()}")
    print(f"ok   {name}: modeshaperd --check-config accepts it")


def check_systemd():
    analyze = shutil.which("systemd-analyze")
    if analyze is None:
        print("skip systemd units: no systemd-analyze")
        return
    units = sorted(glob.glob(os.path.join(ROOT, "deploy", "systemd", "*.service")))
    if not units:
        fail("no units in deploy/systemd")
    with tempfile.TemporaryDirectory(prefix="modeshaper-units-") as root:
        unit_dir = os.path.join(root, "etc", "systemd", "system")
        os.makedirs(unit_dir)
        os.makedirs(os.path.join(root, "usr", "lib", "systemd"))
        shutil.copytree("/usr/lib/systemd/system", os.path.join(root, "usr", "lib", "systemd", "system"), symlinks=True)
        for u in units:
            shutil.copy(u, unit_dir)
        # Stand-ins for every absolute program a unit runs (verify checks they are executable).
        for u in units:
            for line in open(u):
                if line.startswith(("ExecStart=", "ExecStartPre=")):
                    prog = line.split("=", 1)[1].lstrip("-@:+!").split()[0]
                    dst = os.path.join(root, prog.lstrip("/"))
                    os.makedirs(os.path.dirname(dst), exist_ok=True)
                    if not os.path.exists(dst):
                        shutil.copy("/bin/true", dst)
        instances = [os.path.basename(u).replace("@.service", "@check.service") for u in units]
        r = subprocess.run([analyze, "verify", "--root=" + root, *instances], capture_output=True, text=True, timeout=120)
        if r.returncode != 0 or r.stderr.strip():
            fail(f"systemd-analyze verify: rc {r.returncode}\n{r.stderr}")
        for i in instances:
            print(f"ok   systemd-analyze verify {i}")
        for u in units:
            r = subprocess.run([analyze, "security", "--offline=yes", "--root=" + root, u], capture_output=True,
                               text=True, timeout=120)
            last = (r.stdout.strip().splitlines() or [""])[-1]
            print(f"info {os.path.basename(u)}: {last.strip()}")


def main():
    try:
        check_k8s()
        with open(os.path.join(ROOT, "deploy", "systemd", "modeshaperd.toml")) as f:
            check_server_config("deploy/systemd/modeshaperd.toml", f.read())
        check_systemd()
    except AssertionError as e:
        print(f"FAIL {e}")
        return 1
    print("deploy checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
