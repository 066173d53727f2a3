#!/usr/bin/python3
"""Checks deploy/k8s/*.yaml (issue 14): every field against the Kubernetes API types of Debian's
python3-kubernetes (22.6, the 1.22 API) plus the few newer fields these manifests use on
purpose, and the wiring a typo would break silently: selectors, ports, probes, volumes, the
shard count of the Indexed Job, and every mppi-server / mppi-db flag against the tools' --help.
Debian's kubectl (1.20) validates only against a live API server, so it is not used.
  usage: k8s_manifests_check.py DEPLOY_K8S_DIR MPPI_SERVER MPPI_DB
"""
import glob
import os
import re
import subprocess
import sys

import yaml

try:
    import kubernetes.client as k8s
except ImportError:
    print("SKIP: python3-kubernetes is not installed")
    sys.exit(77)

# Fields newer than the 1.22 API of the packaged client: the native gRPC probe (GA in 1.27) and
# per-index backoff of Indexed Jobs (1.29 beta).
NEWER_FIELDS = {
    ("V1Probe", "grpc"): {"port": int, "service": str},
    ("V1JobSpec", "backoffLimitPerIndex"): int,
}
KINDS = {("apps/v1", "Deployment"): "V1Deployment", ("v1", "Service"): "V1Service",
         ("batch/v1", "Job"): "V1Job", ("v1", "PersistentVolumeClaim"): "V1PersistentVolumeClaim"}
errors = []


def error(where, message):
    errors.append(f"{where}: {message}")


def check_type(value, type_name, where):
    """Walks `value` against the client's model `type_name` (e.g. 'V1PodSpec', 'list[V1Container]')."""
    if type_name.startswith("list["):
        if not isinstance(value, list):
            return error(where, f"expected a list, got {type(value).__name__}")
        for i, item in enumerate(value):
            check_type(item, type_name[5:-1], f"{where}[{i}]")
        return
    if type_name.startswith("dict("):
        if not isinstance(value, dict):
            return error(where, "expected a mapping")
        return
    scalars = {"str": (str,), "int": (int,), "bool": (bool,), "float": (int, float), "object": (object,),
               "datetime": (str,)}
    if type_name in scalars:
        if not isinstance(value, scalars[type_name]) or (type_name == "int" and isinstance(value, bool)):
            error(where, f"expected {type_name}, got {value!r}")
        return
    model = getattr(k8s, type_name, None)
    if model is None:
        return error(where, f"unknown type {type_name}")
    if not isinstance(value, dict):
        return error(where, f"expected a {type_name} mapping, got {value!r}")
    json_to_attr = {v: k for k, v in model.attribute_map.items()}
    for key, item in value.items():
        newer = NEWER_FIELDS.get((type_name, key))
        if newer is not None:
            if isinstance(newer, dict):
                if not isinstance(item, dict) or set(item) - set(newer):
                    error(f"{where}.{key}", f"expected keys among {sorted(newer)}")
            elif not isinstance(item, newer):
                error(f"{where}.{key}", f"expected {newer.__name__}")
            continue
        if key not in json_to_attr:
            error(f"{where}.{key}", f"no such field in {type_name}")
            continue
        attr_type = model.openapi_types[json_to_attr[key]]
        if attr_type == "object" or attr_type.startswith("IntOrString"):
            continue
        check_type(item, attr_type, f"{where}.{key}")


def tool_flags(command):
    text = subprocess.run(command, capture_output=True, text=True, check=False).stdout
    return set(re.findall(r"(--[a-z][a-z0-9-]*)", text))


def main():
    folder, server, db_tool = sys.argv[1:4]
    server_flags = tool_flags([server, "--help"])
    db_flags = {sub: tool_flags([db_tool, sub, "--help"]) | tool_flags([db_tool, "--help"])
                for sub in ("init", "generate", "merge")}
    docs = []
    for path in sorted(glob.glob(os.path.join(folder, "*.yaml"))):
        with open(path) as f:
            for i, doc in enumerate(yaml.safe_load_all(f)):
                if doc is not None:
                    docs.append((f"{os.path.basename(path)}#{i}", doc))
    if not docs:
        error(folder, "no manifests")
    claims = {d["metadata"]["name"] for _, d in docs if d.get("kind") == "PersistentVolumeClaim"}
    pod_labels = {}
    for where, doc in docs:
        model = KINDS.get((doc.get("apiVersion"), doc.get("kind")))
        if model is None:
            error(where, f"unexpected apiVersion/kind {doc.get('apiVersion')}/{doc.get('kind')}")
            continue
        check_type(doc, model, where)
        name = doc.get("metadata", {}).get("name", "")
        if not re.fullmatch(r"[a-z0-9]([-a-z0-9]*[a-z0-9])?", name):
            error(where, f"metadata.name {name!r} is not a DNS label")
        template = doc.get("spec", {}).get("template")
        if template is None:
            continue
        pod = template.get("spec", {})
        labels = template.get("metadata", {}).get("labels", {})
        selector = doc["spec"].get("selector", {}).get("matchLabels")
        if selector is not None and any(labels.get(k) != v for k, v in selector.items()):
            error(where, "the selector does not match the pod template's labels")
        pod_labels[name] = (labels, pod)
        volumes = {v["name"]: v for v in pod.get("volumes", [])}
        for v in volumes.values():
            claim = v.get("persistentVolumeClaim", {}).get("claimName")
            if claim is not None and claim not in claims:
                error(where, f"volume {v['name']} claims {claim}, which no manifest defines")
        for c in pod.get("containers", []):
            ports = {p["containerPort"] for p in c.get("ports", [])}
            for probe in ("readinessProbe", "livenessProbe"):
                port = c.get(probe, {}).get("grpc", {}).get("port")
                if port is not None and port not in ports:
                    error(where, f"{probe} asks port {port}, the container opens {sorted(ports)}")
            for m in c.get("volumeMounts", []):
                if m["name"] not in volumes:
                    error(where, f"mount {m['name']} has no volume")
            words = " ".join(c.get("command", []) + c.get("args", []))
            if "mppi-server" in c.get("name", "") and c.get("args"):
                for flag in re.findall(r"(--[a-z][a-z0-9-]*)", words):
                    if flag not in server_flags:
                        error(where, f"mppi-server has no flag {flag}")
            for sub, rest in re.findall(r"mppi-db (?:--db \S+ )?(init|generate|merge)((?:(?!mppi-db|&&).)*)", words):
                for flag in re.findall(r"(--[a-z][a-z0-9-]*)", rest):
                    if flag not in db_flags[sub]:
                        error(where, f"mppi-db {sub} has no flag {flag}")
            if doc["kind"] == "Job" and doc["spec"].get("completionMode") == "Indexed":
                shards = re.findall(r"--shard \$JOB_COMPLETION_INDEX/(\d+)", words)
                if not shards or any(int(n) != doc["spec"].get("completions") for n in shards):
                    error(where, f"--shard $JOB_COMPLETION_INDEX/n must have n = completions ({doc['spec'].get('completions')})")
    for where, doc in docs:
        if doc.get("kind") != "Service":
            continue
        selector = doc["spec"].get("selector", {})
        targets = [(labels, pod) for labels, pod in pod_labels.values()
                   if all(labels.get(k) == v for k, v in selector.items())]
        if not targets:
            error(where, "the selector matches no pod template")
        for port in doc["spec"].get("ports", []):
            target = port.get("targetPort")
            names = {p.get("name") for _, pod in targets for c in pod["containers"] for p in c.get("ports", [])}
            if isinstance(target, str) and target not in names:
                error(where, f"targetPort {target} is no container port name")
        if doc["metadata"]["name"] == "mppi-server" and doc["spec"].get("clusterIP") != "None":
            error(where, "mppi-server's Service must be headless (clusterIP: None) for client-side balancing")
    for e in errors:
        print("FAIL:", e)
    print(f"{len(docs)} manifests, {len(errors)} problems")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
