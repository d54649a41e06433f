#!/usr/bin/env python3
"""Checks docker/k8s against itself and against docker/Dockerfile.

Only what can be known offline: every file parses as YAML, and the names,
ports, paths, user and token plumbing agree between the manifests and the
image. It does not run Kubernetes. Usage: check_manifests.py SOURCE_DIR
"""
import pathlib
import re
import sys

import yaml

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)


def load(directory):
    docs = {}
    for path in sorted(directory.glob("*.yaml")):
        for doc in yaml.safe_load_all(path.read_text()):
            check(isinstance(doc, dict) and "kind" in doc,
                  f"{path.name}: a document without a kind")
            docs.setdefault(doc["kind"], []).append((path.name, doc))
    return docs


def one(docs, kind):
    found = docs.get(kind, [])
    check(len(found) == 1, f"expected one {kind}, found {len(found)}")
    return found[0][1] if found else {}


def dockerfile_facts(text):
    entry = re.search(r'^ENTRYPOINT \[(.*)\]$', text, re.M).group(1)
    args = [a.strip().strip('"') for a in entry.split(",")]
    listen = args[args.index("--listen") + 1]
    return {
        "port": int(re.search(r"^EXPOSE (\d+)$", text, re.M).group(1)),
        "listen_port": int(listen.rsplit(":", 1)[1]),
        "data_dir": args[args.index("--data-dir") + 1],
        "uid": int(re.search(r"useradd --uid (\d+)", text).group(1)),
        "gid": int(re.search(r"groupadd --gid (\d+)", text).group(1)),
    }


def env_of(container):
    return {e["name"]: e.get("value") for e in container.get("env", [])}


def token_mount(pod, container, secret_name, token_key):
    """The token file path the pod's container sees, checked on the way."""
    volumes = {v["name"]: v for v in pod.get("volumes", [])}
    for mount in container.get("volumeMounts", []):
        secret = volumes.get(mount["name"], {}).get("secret")
        if secret:
            check(secret["secretName"] == secret_name,
                  f"mounts Secret {secret['secretName']}, not {secret_name}")
            check(mount.get("readOnly") is True, "token mount not read-only")
            return mount["mountPath"] + "/" + token_key
    failures.append(f"container {container['name']} mounts no Secret")
    return None


def check_pod_user(pod, facts, what):
    ctx = pod.get("securityContext", {})
    check(ctx.get("runAsUser") == facts["uid"],
          f"{what}: runAsUser is not the image's uid {facts['uid']}")
    check(ctx.get("runAsGroup") == facts["gid"],
          f"{what}: runAsGroup is not the image's gid {facts['gid']}")
    check(ctx.get("fsGroup") == facts["gid"],
          f"{what}: fsGroup must be {facts['gid']} to write the volume")


def check_tier(docs, facts):
    sts = one(docs, "StatefulSet")
    svc = one(docs, "Service")
    secret = one(docs, "Secret")
    pod = sts["spec"]["template"]["spec"]
    labels = sts["spec"]["template"]["metadata"]["labels"]
    check(sts["spec"]["selector"]["matchLabels"].items() <= labels.items(),
          "StatefulSet selector does not match its pods")
    check(sts["spec"]["serviceName"] == svc["metadata"]["name"],
          "StatefulSet serviceName is not the Service")
    check(svc["spec"].get("clusterIP") == "None", "Service is not headless")
    check(svc["spec"]["selector"].items() <= labels.items(),
          "Service selector does not match the pods")
    [container] = pod["containers"]
    ports = {p["name"]: p["containerPort"] for p in container["ports"]}
    [svc_port] = svc["spec"]["ports"]
    check(ports.get(svc_port["targetPort"]) == facts["listen_port"],
          "Service targetPort is not the port sigmad listens on")
    check(svc_port["port"] == facts["port"], "Service port is not EXPOSE's")
    claims = [c["metadata"]["name"] for c in sts["spec"]["volumeClaimTemplates"]]
    mounts = {m["name"]: m["mountPath"] for m in container["volumeMounts"]}
    check(len(claims) == 1 and mounts.get(claims[0]) == facts["data_dir"],
          f"the claim is not mounted at --data-dir {facts['data_dir']}")
    check(secret["stringData"]["token"] == "",
          "secret.yaml must hold an empty placeholder, never a token")
    [key] = secret["stringData"].keys()
    path = token_mount(pod, container, secret["metadata"]["name"], key)
    check(env_of(container).get("SIGMAD_TOKEN_FILE") == path,
          "SIGMAD_TOKEN_FILE is not the mounted token")
    check_pod_user(pod, facts, "StatefulSet")
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        command = container.get(probe, {}).get("exec", {}).get("command", [])
        check(command[:2] == ["sigmactl", "ping"], f"{probe} is not a ping")
        addr = command[command.index("--addr") + 1] if "--addr" in command \
            else ""
        check(addr == f"127.0.0.1:{facts['listen_port']}",
              f"{probe} pings {addr!r}, not the daemon's port")
    return sts, svc, secret


def check_client_job(docs, facts, sts, svc, secret):
    job = one(docs, "Job")
    pod = job["spec"]["template"]["spec"]
    [container] = pod["containers"]
    env = env_of(container)
    expected = ",".join(
        f"{sts['metadata']['name']}-{i}.{svc['metadata']['name']}:"
        f"{svc['spec']['ports'][0]['port']}"
        for i in range(sts["spec"]["replicas"]))
    check(env.get("SIGMAD_ADDR") == expected,
          f"the Job's SIGMAD_ADDR is not every replica: {expected}")
    [key] = secret["stringData"].keys()
    path = token_mount(pod, container, secret["metadata"]["name"], key)
    check(env.get("SIGMAD_TOKEN_FILE") == path,
          "the Job's SIGMAD_TOKEN_FILE is not its mounted token")
    check_pod_user(pod, facts, "Job")


def check_tls(source, sts):
    """docker/k8s/tls (the overlay) and docker/compose.tls.yaml: the flags
    name files under the mount the Secret (or directory) provides, and the
    probes' sigmactl gets SIGMAD_TLS and a CA from there too."""
    overlay = load(source / "docker" / "k8s" / "tls")
    kustomization = one(overlay, "Kustomization")
    check(kustomization.get("resources") == ["../"],
          "the TLS overlay is not over docker/k8s")
    for patch in kustomization.get("patches", []):
        check((source / "docker" / "k8s" / "tls" / patch["path"]).is_file(),
              f"TLS overlay: no {patch['path']}")
    patch = one(overlay, "StatefulSet")
    check(patch["metadata"]["name"] == sts["metadata"]["name"],
          "the TLS patch names another StatefulSet")
    pod = patch["spec"]["template"]["spec"]
    [container] = pod["containers"]
    base = sts["spec"]["template"]["spec"]["containers"][0]
    check(container["name"] == base["name"],
          "the TLS patch names another container")
    [volume] = pod["volumes"]
    [mount] = [m for m in container["volumeMounts"]
               if m["name"] == volume["name"]]
    check(volume["secret"]["secretName"] == "sigmad-tls",
          "the TLS volume is not the Secret sigmad-tls")
    compose = yaml.safe_load(
        (source / "docker" / "compose.tls.yaml").read_text())["services"]
    for where, args, env, root in (
            ("overlay", container["args"], env_of(container),
             mount["mountPath"]),
            ("compose.tls.yaml", compose["sigmad"]["command"],
             compose["sigmad"]["environment"],
             compose["sigmad"]["volumes"][0].rsplit(":", 2)[1])):
        for flag in ("--tls-cert", "--tls-key"):
            check(flag in args and
                  args[args.index(flag) + 1].startswith(root + "/"),
                  f"{where}: {flag} is not a file under {root}")
        check(env.get("SIGMAD_TLS") == "1" and
              str(env.get("SIGMAD_TLS_CA", "")).startswith(root + "/"),
              f"{where}: the health check's sigmactl gets no TLS or CA")


def main():
    source = pathlib.Path(sys.argv[1])
    k8s = source / "docker" / "k8s"
    docs = load(k8s)
    facts = dockerfile_facts((source / "docker" / "Dockerfile").read_text())
    sts, svc, secret = check_tier(docs, facts)
    check_client_job(docs, facts, sts, svc, secret)
    check_tls(source, sts)
    kustomization = one(docs, "Kustomization")
    for resource in kustomization["resources"]:
        check((k8s / resource).is_file(), f"kustomization: no {resource}")
    check("secret.yaml" not in kustomization["resources"],
          "kustomization must not apply the placeholder Secret")
    for message in failures:
        print("FAIL:", message)
    print(f"{len(failures)} failure(s) in {k8s}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
