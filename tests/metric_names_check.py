#!/usr/bin/python3
"""Every metric that the Grafana dashboard, the alert rules and the Prometheus console name is
one that mppi-server exports (its catalog, `mppi-server --print-metrics`), and every metric the
server exports is shown somewhere (a dashboard panel or the console).

  metric_names_check.py SERVER_EXE DEPLOY_DIR
"""
import json
import pathlib
import re
import subprocess
import sys

server, deploy = sys.argv[1], pathlib.Path(sys.argv[2])
catalog = subprocess.run([server, "--print-metrics"], check=True, capture_output=True, text=True).stdout
exported = {}  # name -> type
for line in catalog.splitlines():
    cells = [c.strip() for c in line.strip("|").split("|")]
    if len(cells) >= 2 and cells[0].startswith("mppi_"):
        exported[cells[0]] = cells[1]
assert len(exported) >= 10, f"the catalog lists {len(exported)} metrics:\n{catalog}"


def base_name(token):
    """mppi_x_seconds_bucket -> mppi_x_seconds for a histogram; the name itself otherwise."""
    for suffix in ("_bucket", "_sum", "_count"):
        stem = token[: -len(suffix)]
        if token.endswith(suffix) and exported.get(stem) == "histogram":
            return stem
    return token


def expressions(path):
    text = path.read_text()
    if path.suffix == ".json":
        panels = json.loads(text)["panels"]
        return " ".join(t["expr"] for p in panels for t in p.get("targets", []))
    return text


sources = {
    "grafana": deploy / "grafana" / "mppi-dashboard.json",
    "rules": deploy / "prometheus" / "mppi_rules.yml",
    "console": deploy / "prometheus" / "consoles" / "mppi.html",
}
problems, shown = [], set()
for what, path in sources.items():
    names = {base_name(t) for t in re.findall(r"\bmppi_[a-z0-9_]+", expressions(path))}
    for name in sorted(names - set(exported)):
        problems.append(f"{path.relative_to(deploy)} names {name}, which mppi-server does not export")
    if what != "rules":
        shown |= names
# Every exported metric on a panel (build info is a label carrier, not a graph).
for name in sorted(set(exported) - shown - {"mppi_build_info"}):
    problems.append(f"mppi-server exports {name}, but neither the Grafana dashboard nor the console shows it")
if problems:
    sys.exit("\n".join(problems))
print(f"{len(exported)} exported metrics; dashboard, rules and console name only these, and show all of them")
