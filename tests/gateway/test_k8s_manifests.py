"""docker/k8s/ parsed (PyYAML) and checked against what docs/operations.md promises: the pieces fit
together (selectors, named ports, the Service behind the Ingress), the routing is the local
gateway's (`hash $arg_room` <-> `upstream-hash-by: "$arg_room"`, the same timeouts), probes and
Prometheus annotations point at the server's real endpoints and ports, every server flag exists,
and the resource requests cover the planned users at the measured per-user cost."""
import math
import pathlib
import re

import yaml

REPO = pathlib.Path(__file__).resolve().parents[2]
K8S = REPO / "docker/k8s"
GATEWAY_CONF = REPO / "docker/nginx/embody-gateway.conf.in"

# docs/operations.md, "Many servers": the plan per server, from docs/performance.md's model.
USERS_PER_SERVER = 200
MILLICORES_PER_USER = 2.5  # 0.25 % of a core per user (match gait, 60 Hz)


def manifests():
    docs = {}
    for path in sorted(K8S.glob("*.yaml")):
        for doc in yaml.safe_load_all(path.read_text()):
            if doc:
                docs[doc["kind"]] = doc
    return docs


def cpu_millicores(value):
    value = str(value)
    return float(value[:-1]) if value.endswith("m") else float(value) * 1000


def mebibytes(value):
    units = {"Mi": 1, "Gi": 1024}
    return float(value[:-2]) * units[value[-2:]]


def server_flags():
    """Every long option embody-server defines (server/app/config.cpp's option table)."""
    text = (REPO / "server/app/config.cpp").read_text()
    return set(re.findall(r'\{"([a-z][a-z-]+)",', text))


def container(docs):
    return docs["Deployment"]["spec"]["template"]["spec"]["containers"][0]


def args_of(c):
    out = {}
    for arg in c["args"]:
        name, _, value = arg[2:].partition("=")
        out[name] = value
    return out


def test_the_folder_has_the_four_kinds_operations_md_names():
    assert set(manifests()) == {"Deployment", "Service", "Ingress", "PodDisruptionBudget"}
    ops = (REPO / "docs/operations.md").read_text()
    for name in ("deployment.yaml", "service.yaml", "ingress.yaml", "poddisruptionbudget.yaml"):
        assert name in ops, f"docs/operations.md does not mention {name}"
        assert (K8S / name).exists()


def test_selectors_and_named_ports_fit_together():
    docs = manifests()
    labels = docs["Deployment"]["spec"]["template"]["metadata"]["labels"]
    for selector in (docs["Deployment"]["spec"]["selector"]["matchLabels"],
                     docs["Service"]["spec"]["selector"],
                     docs["PodDisruptionBudget"]["spec"]["selector"]["matchLabels"]):
        assert selector.items() <= labels.items(), selector
    ports = {p["name"]: p["containerPort"] for p in container(docs)["ports"]}
    service_ports = {p["name"]: p for p in docs["Service"]["spec"]["ports"]}
    for p in service_ports.values():
        assert p["targetPort"] in ports, p
    backend = docs["Ingress"]["spec"]["rules"][0]["http"]["paths"][0]["backend"]["service"]
    assert backend["name"] == docs["Service"]["metadata"]["name"]
    assert backend["port"]["name"] in service_ports
    args = args_of(container(docs))
    assert int(args["port"]) == ports["ws"]
    assert args["listen"] == "0.0.0.0"
    assert args["metrics-listen"] == f"0.0.0.0:{ports['metrics']}"


def test_every_server_flag_exists():
    flags = server_flags()
    assert "metrics-listen" in flags and "max-connections" in flags  # the parse found the table
    for name in args_of(container(manifests())):
        assert name in flags, f"embody-server has no --{name}"


def test_probes_and_prometheus_point_at_the_servers_endpoints():
    docs = manifests()
    c = container(docs)
    assert c["readinessProbe"]["httpGet"] == {"path": "/readyz", "port": "ws"}
    assert c["livenessProbe"]["httpGet"] == {"path": "/healthz", "port": "ws"}
    annotations = docs["Deployment"]["spec"]["template"]["metadata"]["annotations"]
    assert annotations["prometheus.io/scrape"] == "true"
    assert annotations["prometheus.io/path"] == "/metrics"
    ports = {p["name"]: p["containerPort"] for p in c["ports"]}
    assert int(annotations["prometheus.io/port"]) == ports["metrics"]
    # The server's own endpoints (server/net/http_session.cpp).
    http = (REPO / "server/net/http_session.cpp").read_text()
    for path in ("/readyz", "/healthz", "/metrics"):
        assert f'"{path}"' in http


def test_the_ingress_routes_like_the_local_gateway():
    annotations = manifests()["Ingress"]["metadata"]["annotations"]
    conf = GATEWAY_CONF.read_text()
    assert annotations["nginx.ingress.kubernetes.io/upstream-hash-by"] == "$arg_room"
    assert "hash $arg_room consistent;" in conf
    for key, directive in (("proxy-read-timeout", "proxy_read_timeout"),
                           ("proxy-send-timeout", "proxy_send_timeout")):
        local = re.search(rf"{directive} (\d+)s;", conf)
        assert local, directive
        assert annotations[f"nginx.ingress.kubernetes.io/{key}"] == local.group(1)
        assert int(local.group(1)) >= 3600  # long-lived sockets
    assert annotations["nginx.ingress.kubernetes.io/proxy-buffering"] == "off"
    assert "http_503" in annotations["nginx.ingress.kubernetes.io/proxy-next-upstream"]
    assert "proxy_next_upstream error timeout http_502 http_503;" in conf


def test_resources_cover_the_planned_users_at_the_measured_cost():
    performance = (REPO / "docs/performance.md").read_text()
    assert "0.25 % of a core" in performance  # the per-user cost the plan uses
    ops = (REPO / "docs/operations.md").read_text()
    assert f"{USERS_PER_SERVER} users per server" in ops
    docs = manifests()
    c = container(docs)
    requests = c["resources"]["requests"]
    assert cpu_millicores(requests["cpu"]) >= USERS_PER_SERVER * MILLICORES_PER_USER
    assert "cpu" not in c["resources"].get("limits", {}), "a CPU limit throttles ticks"
    assert mebibytes(requests["memory"]) >= 64
    assert mebibytes(c["resources"]["limits"]["memory"]) >= mebibytes(requests["memory"])
    assert int(args_of(c)["max-connections"]) >= USERS_PER_SERVER
    # The replica count follows the rule in operations.md for its example.
    example_users = 400
    assert docs["Deployment"]["spec"]["replicas"] == math.ceil(example_users / USERS_PER_SERVER) + 1


def test_a_drained_pods_members_can_all_reconnect_through_the_ingress_at_once():
    # Behind the Ingress every client arrives from the controller's few addresses, so the default
    # cap on connections not yet joined per address (32) would refuse most of a room's reconnect.
    args = args_of(container(manifests()))
    assert int(args["max-pending-per-address"]) >= USERS_PER_SERVER
    assert "--max-pending-per-address" in (REPO / "docs/operations.md").read_text()


def test_drains_are_bounded_and_one_at_a_time():
    docs = manifests()
    spec = docs["Deployment"]["spec"]
    # The server exits within 5 s of SIGTERM (server/main.cpp's watchdog); the grace is above it.
    assert spec["template"]["spec"]["terminationGracePeriodSeconds"] >= 5
    assert spec["strategy"]["rollingUpdate"]["maxUnavailable"] == 0
    assert docs["PodDisruptionBudget"]["spec"]["maxUnavailable"] == 1
