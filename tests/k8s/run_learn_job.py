#!/usr/bin/env python3
"""Runs docker/k8s/learn-job.yaml's exact script against three local daemons.

Three sigmad processes on 127.0.0.1 ephemeral ports stand in for the
StatefulSet's replicas; the Job's script runs under its own `/bin/sh -ec`
with SIGMAD_ADDR set to their list instead of the in-cluster names, twice
(a re-run closes the first run's sessions). Its sessions and its learning
job must land on the replica that the first tag places on, computed here
by a separate implementation of the hash (client/lib/placement.h).
Usage: run_learn_job.py SOURCE_DIR SIGMAD SIGMACTL
"""
import json
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import yaml

MASK = (1 << 64) - 1


def score(replica, key):
    h = 0xcbf29ce484222325
    for byte in key.encode() + b"\0" + replica.encode():
        h = ((h ^ byte) * 0x100000001b3) & MASK
    h = ((h ^ (h >> 30)) * 0xbf58476d1ce4e5b9) & MASK
    h = ((h ^ (h >> 27)) * 0x94d049bb133111eb) & MASK
    return h ^ (h >> 31)


def place(replicas, key):
    return max(replicas, key=lambda r: (score(r, key), [-ord(c) for c in r]))


def start_daemon(sigmad, directory):
    port_file = directory / "port"
    log = open(directory / "log", "w")
    process = subprocess.Popen(
        [sigmad, "--listen", "127.0.0.1:0", "--port-file", str(port_file),
         "--data-dir", str(directory / "data"), "--log-level", "warn"],
        stdout=log, stderr=subprocess.STDOUT, env=clean_env())
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and process.poll() is None:
        text = port_file.read_text() if port_file.exists() else ""
        if text.strip().isdigit():
            return process, "127.0.0.1:" + text.strip()
        time.sleep(0.05)
    process.kill()
    sys.exit(f"sigmad did not start: {(directory / 'log').read_text()}")


def clean_env():
    env = dict(os.environ)
    for name in ("SIGMAD_ADDR", "SIGMAD_TOKEN", "SIGMAD_TOKEN_FILE"):
        env.pop(name, None)
    return env


def job_script(source):
    job = yaml.safe_load((source / "docker/k8s/learn-job.yaml").read_text())
    [container] = job["spec"]["template"]["spec"]["containers"]
    assert container["command"] == ["/bin/sh", "-ec"], container["command"]
    assert container["workingDir"] == "/tmp", container["workingDir"]
    [script] = container["args"]
    return script


def sigmactl(path, args, env):
    run = subprocess.run([path] + args, env=env, capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def main():
    source = pathlib.Path(sys.argv[1])
    sigmad, sigmactl_path = (str(pathlib.Path(a).resolve()) for a in sys.argv[2:4])
    script = job_script(source)
    root = pathlib.Path(tempfile.mkdtemp(prefix="k8s_learn_job_"))
    daemons = []
    try:
        for i in range(3):
            (root / f"d{i}").mkdir()
            daemons.append(start_daemon(sigmad, root / f"d{i}"))
        replicas = [address for _, address in daemons]
        env = clean_env()
        env["SIGMAD_ADDR"] = ",".join(replicas)
        bin_dir = root / "bin"
        bin_dir.mkdir()
        os.symlink(sigmactl_path, bin_dir / "sigmactl")
        env["PATH"] = f"{bin_dir}:{env.get('PATH', '/usr/bin:/bin')}"
        (root / "work").mkdir()
        # Every replica answers before the script's own wait loop runs.
        pings = sigmactl(sigmactl_path, ["ping", "--json"], env)["replicas"]
        assert len(pings) == 3, pings
        home = place(replicas, "d1")
        for round_ in range(2):
            run = subprocess.run(["/bin/sh", "-ec", script], cwd=root / "work",
                                 env=env, capture_output=True, text=True,
                                 timeout=240)
            assert run.returncode == 0, run.stdout + run.stderr
            summary = rf"^job +j-{round_ + 1}@{re.escape(home)} succeeded"
            assert re.search(summary, run.stdout, re.M), run.stdout
        sessions = sigmactl(sigmactl_path, ["sessions", "--json"],
                            env)["sessions"]
        assert len(sessions) == 25, len(sessions)  # the second run's 5 + 20
        assert {s["replica"] for s in sessions} == {home}, sessions
        print(f"the Job's script ran twice over {len(replicas)} replicas; "
              f"its sessions and jobs are on {home}, where d1 places")
        return 0
    finally:
        for process, _ in daemons:
            process.send_signal(signal.SIGTERM)
        for process, _ in daemons:
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
