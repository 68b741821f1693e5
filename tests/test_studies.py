"""Studies (adaptive_control_ros.studies): spec checks, a tiny tune and sweep on an embedded
Dask cluster, the cluster's listening addresses, SIGINT and --resume, and a real
``dask scheduler`` with two ``dask worker`` processes on loopback, one of them killed mid-sweep.

Trials are short (0.5-1 s of sim time on the TR-robot); every wait is on a condition (a trial
recorded, workers registered, a process exited), with generous upper bounds.
"""
from __future__ import annotations

import copy
import fcntl
import io
import json
import os
import select
import signal
import socket
import ssl
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path
from typing import Optional

import psutil
import pytest
import yaml

from adaptive_control_ros.studies import SpecError, load_spec, run_study
from adaptive_control_ros.studies.__main__ import main as study_main
from adaptive_control_ros.studies.engine import Engine, Progress
from adaptive_control_ros.studies.spec import parse_spec
from adaptive_control_ros.studies.sweep import point_case, sweep_points
from adaptive_control_ros.studies.trial import run_case

PLANT = {"file": "plant_sim_ros/config/tr_robot.yaml"}
REFERENCE = {"file": "trajectory_ros/config/tr_circle.yaml"}
COMPOSITE = "adaptive_control_ros/config/tr_composite.yaml"
DIRECT = "adaptive_control_ros/config/tr_direct.yaml"
METRICS = ("rms_position_error", "max_position_error", "rms_effort", "rms_effort_rate",
           "settling_time")


def tune_spec(**tune) -> dict:
    """Composite with weak gains (kd = 10, Lambda = 2) as the baseline, 1 s."""
    return copy.deepcopy({"name": "tiny_tune", "plant": PLANT, "reference": REFERENCE,
            "law": {"file": COMPOSITE, "set": {"kd": [10.0, 10.0], "lam": [2.0, 2.0]}},
            "duration": 1.0, "metric": {"window": [0.5, 1.0]},
            "tune": {"trials": 8, "seed": 4, "space": {"kd": {"low": 100.0, "high": 800.0, "log": True},
                                                     "lam": {"low": 5.0, "high": 50.0}}, **tune}})


def sweep_spec(points_per_law: int = 4, duration: float = 0.5) -> dict:
    """direct and composite x b on phi x random initial x offsets."""
    return copy.deepcopy({"name": "tiny_sweep", "plant": {**PLANT, "set": {"joint_damping": [0.0, 0.0]}},
            "reference": REFERENCE, "duration": duration,
            "metric": {"window": [0.0, duration]},
            "sweep": {"laws": [{"name": "direct", "file": DIRECT},
                               {"name": "composite", "file": COMPOSITE}],
                      "grid": {"joint_damping[1]": [0.0, 100.0]},
                      "random": {"samples": points_per_law // 2, "seed": 9,
                                 "ranges": {"initial_position[0]": {"low": -0.36, "high": -0.34}}}}})


def write(tmp_path: Path, name: str, spec: dict) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def records(out: Path, cases: bool = False) -> list[dict]:
    """trials.jsonl's trial (or point) records; with ``cases``, a tune's case records."""
    rows = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines() if line]
    return [r for r in rows if (r.get("kind") == "case") == cases]


def wait_for(condition, timeout: float, what: str, poll: float = 0.05) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            raise AssertionError(f"within {timeout} s: {what} did not happen")
        time.sleep(poll)


# -- spec errors ----------------------------------------------------------------------------
@pytest.mark.parametrize("change, named", [
    (lambda s: s.update(colour="red"), "colour"),
    (lambda s: s["metric"].update(windw=[0, 1]), "windw"),
    (lambda s: s["tune"]["space"]["kd"].update(low=900.0), "tune.space.kd"),
    (lambda s: s["tune"]["space"]["kd"].update(low=-1.0), "tune.space.kd"),
    (lambda s: s["tune"]["space"].update(kp={"low": 1.0, "high": 2.0}), "kp"),
    (lambda s: s["tune"]["space"].update(lam={"low": 1.0, "high": 1e9}), "tune.space.lam"),
    (lambda s: s["law"]["set"].update(controller="slotine"), "slotine"),
    (lambda s: s["plant"].update(set={"joint_dampng": [0.0, 1.0]}), "joint_dampng"),
    (lambda s: s["metric"].update(window=[0.8, 2.0]), "metric.window"),
])
def test_spec_errors_name_the_key(change, named):
    spec = tune_spec()
    change(spec)
    with pytest.raises(SpecError, match=named.replace("[", r"\[").replace(".", r"\.")):
        parse_spec(spec)


def test_bad_spec_refused_before_anything_runs(tmp_path, capsys):
    spec = sweep_spec()
    spec["sweep"]["laws"].append({"name": "pd", "set": {"controller": "pd"}})
    out = tmp_path / "never"
    assert study_main([str(write(tmp_path, "bad", spec)), "--out", str(out)]) == 2
    stderr = capsys.readouterr().err
    assert "sweep.laws[2]" in stderr and "unknown law 'pd'" in stderr, stderr
    assert not out.exists()


# -- progress -------------------------------------------------------------------------------
def test_progress_plain_lines_off_a_terminal():
    stream = io.StringIO()
    progress = Progress(total=20, done=4, label="study", stream=stream)  # a line per 2 trials
    for objective in [3.0, 1.0, None, 2.0] * 4:
        progress.update(objective)
    progress.close()
    lines = stream.getvalue().splitlines()
    assert [line.split(":")[1].split(",")[0].strip() for line in lines] == \
        [f"{k}/20 trials" for k in range(6, 21, 2)], lines
    assert all(", best 1, ETA " in line for line in lines[1:]), lines


def test_progress_bar_on_a_terminal():
    """A pseudo-terminal gets tqdm's bar: trials done of total and the best so far."""
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # 100 columns
    with os.fdopen(slave, "w") as terminal:
        progress = Progress(total=5, done=0, label="study", stream=terminal)
        assert progress.bar is not None
        for objective in (0.5, 0.25, None, 0.75, 1.0):
            progress.update(objective)
        progress.close()
        terminal.flush()
        text = b""
        while select.select([master], [], [], 0)[0]:
            text += os.read(master, 65536)
    os.close(master)
    shown = text.decode(errors="replace")
    assert "5/5" in shown and "best 0.25" in shown, shown


# -- embedded cluster -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def engine():
    """One embedded cluster of two workers for the in-process studies of this module."""
    with Engine(workers=2) as opened:
        yield opened


@pytest.mark.processes
def test_embedded_cluster_listens_on_loopback_only(engine):
    assert len(engine.worker_addresses()) == 2
    listening = []
    for proc in [psutil.Process(), *psutil.Process().children(recursive=True)]:
        listening += [(proc.pid, c.laddr.ip, c.laddr.port) for c in proc.net_connections("inet")
                      if c.status == psutil.CONN_LISTEN]
    # the scheduler here, two nannies and two workers in child processes
    assert len({pid for pid, _, _ in listening}) >= 3, listening
    assert {ip for _, ip, _ in listening} == {"127.0.0.1"}, listening
    assert all(a.startswith("tcp://127.0.0.1:") for a in engine.worker_addresses())


@pytest.mark.processes
def test_tiny_tune_beats_the_baseline(tmp_path, engine):
    spec = load_spec(write(tmp_path, "tune", tune_spec()))
    summary = run_study(spec, tmp_path / "out", engine=engine, confirm=False)
    rows = records(tmp_path / "out")
    assert len(rows) == 9 and summary["trials_recorded"] == 8  # the baseline and 8 trials
    assert summary["status"] == {"ok": 9}
    assert summary["best"]["objective"] < summary["baseline"]["objective"], summary
    assert len({r["worker"] for r in rows}) == 2  # both workers ran trials
    best = yaml.safe_load((tmp_path / "out" / "best.yaml").read_text())["controller"]["ros__parameters"]
    assert best["controller"] == "composite" and best["kd"] == [summary["best"]["values"]["kd"]] * 2
    for name in ("trials.csv", "summary.json", "objective.png", "best_vs_baseline.png"):
        assert (tmp_path / "out" / name).is_file(), name


@pytest.mark.ros
def test_tune_best_confirmed_through_the_ros_graph(tmp_path, engine, monkeypatch):
    """The best gains of a 2-trial tune once through the lockstep graph (recorder, trajectory,
    controller and plant nodes of scripts/experiments/lib.sh, best.yaml as the controller's
    parameters): the bag's metrics equal the trial's to 1e-9. Started as study.sh is, from the
    spec's folder with a relative --out (confirm.sh runs in a folder of its own: a relative
    params file path once failed there)."""
    from msgs_schema.testing import require_isolated_network

    require_isolated_network()
    spec = tune_spec(trials=2)
    spec.update(duration=0.5, metric={"window": [0.2, 0.5]})
    write(tmp_path, "confirm", spec)
    monkeypatch.chdir(tmp_path)
    assert study_main(["confirm.yaml", "--out", "out", "--scheduler",
                       engine.cluster.scheduler_address, "--no-isolation"]) == 0
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    confirmation = summary["confirmation"]
    nominal = confirmation["nominal"]
    assert confirmation["ok"] and nominal["largest_difference"] <= 1e-9, confirmation
    assert "worst" not in confirmation  # a nominal tune has no other condition
    best = yaml.safe_load((out / "best.yaml").read_text())["controller"]["ros__parameters"]
    ran = yaml.safe_load((out / "confirmation" / "nominal" / "controller.yaml").read_text())
    assert ran["controller"]["ros__parameters"] == best
    for m in METRICS:
        assert nominal["metrics"][m] == pytest.approx(summary["best"][m], abs=1e-9)


@pytest.mark.processes
def test_refused_gains_recorded_and_never_run(tmp_path, engine):
    """kd from 3000 to 5000 passes the sampled-data limit (about 950 on the TR-robot at 1 ms)."""
    spec = tune_spec(trials=6, space={"kd": {"low": 3000.0, "high": 5000.0}})
    summary = run_study(load_spec(write(tmp_path, "refused", spec)), tmp_path / "out",
                        engine=engine, confirm=False)
    rows = [r for r in records(tmp_path / "out") if r["trial"] != "baseline"]
    assert summary["status"] == {"ok": 1, "refused": 6}
    assert all("sampled-data stability limit" in r["reason"] and r["worker"] == "" for r in rows)


@pytest.mark.processes
def test_tiny_sweep_equals_serial_inprocess_runs(tmp_path, engine):
    spec = load_spec(write(tmp_path, "sweep", sweep_spec()))
    summary = run_study(spec, tmp_path / "out", engine=engine)
    rows = {r["trial"]: r for r in records(tmp_path / "out")}
    points = sweep_points(spec)
    assert len(points) == 8 and sorted(rows) == list(range(8)) and summary["status"] == {"ok": 8}
    for point in points:
        serial = run_case(point_case(spec, point))
        for m in METRICS:
            assert rows[point["trial"]][m] == serial[m], (point, m)  # bit for bit
    assert len({r["values"]["initial_position[0]"] for r in rows.values()}) == 2


@pytest.mark.processes
def test_diverged_run_recorded_as_failed(tmp_path, engine):
    """Direct with Gamma = 1e7 I: MuJoCo diverges within 10 ms; the sweep goes on."""
    spec = sweep_spec()
    spec["sweep"] = {"laws": [{"name": "direct", "file": DIRECT},
                              {"name": "wild", "file": DIRECT, "set": {"gamma": [1e7] * 3}}],
                     "grid": {"joint_damping[1]": [0.0]}}
    summary = run_study(load_spec(write(tmp_path, "diverge", spec)), tmp_path / "out", engine=engine)
    rows = {r["law"]: r for r in records(tmp_path / "out")}
    assert summary["status"] == {"ok": 1, "failed": 1}
    assert rows["wild"]["status"] == "failed" and "SimulationDiverged" in rows["wild"]["reason"]
    assert rows["direct"]["status"] == "ok" and rows["direct"]["max_position_error"] < 0.01


def test_joint_friction_is_coulomb_friction():
    """The plant's joint_friction (MuJoCo frictionloss) on the TR-robot's carriage x (5 kg in
    all at phi = 0, where x and phi decouple): 20 N against 5 N of friction accelerates it at
    (20 - 5) / 5 = 3 m/s^2 (x(0.5 s) = 0.375 m); 4 N does not move it beyond the soft
    constraint's creep (frictionless: 0.1 m)."""
    from adaptive_control_ros.build import build_plant

    def x_after(push: float, friction: float) -> float:
        plant = build_plant({"model": "tr_robot", "joint_friction": [friction, 0.0]})
        for _ in range(500):
            plant.step([push, 0.0])
        return float(plant.position[0])

    assert x_after(20.0, 5.0) == pytest.approx(0.375, rel=1e-3)
    assert x_after(20.0, 0.0) == pytest.approx(0.5, rel=1e-3)
    assert x_after(4.0, 0.0) == pytest.approx(0.1, rel=1e-3)
    assert abs(x_after(4.0, 5.0)) < 1e-3
    with pytest.raises(ValueError, match="joint_friction"):
        build_plant({"model": "tr_robot", "joint_friction": [-1.0, 0.0]})


@pytest.mark.processes
def test_sweep_over_friction_changes_the_metric(tmp_path, engine):
    """A sweep over dry friction on phi (unknown to the law): every point runs, and the error
    grows with the friction."""
    spec = sweep_spec(duration=0.5)
    spec["plant"]["set"]["joint_friction"] = [0.0, 0.0]
    spec["sweep"] = {"laws": [{"name": "composite", "file": COMPOSITE}],
                     "grid": {"joint_friction[1]": [0.0, 2.0, 8.0]}}
    summary = run_study(load_spec(write(tmp_path, "friction", spec)), tmp_path / "out", engine=engine)
    assert summary["status"] == {"ok": 3}
    rows = sorted(records(tmp_path / "out"), key=lambda r: r["values"]["joint_friction[1]"])
    errors = [r["rms_position_error"] for r in rows]
    assert errors[0] < errors[1] < errors[2], errors
    header = (tmp_path / "out" / "trials.csv").read_text().splitlines()[0]
    assert "joint_friction[1]" in header and header.endswith("worker"), header


@pytest.mark.processes
@pytest.mark.parametrize("kind", ["sweep", "tune"])
def test_sigint_keeps_finished_points_and_resume_completes(tmp_path, engine, kind):
    """study.sh's process on the module's cluster (--scheduler: no cluster start-up twice)."""
    # 40 points or 24 trials: after the first is recorded, the rest take seconds, so SIGINT
    # lands mid-study however loaded the machine (with 8 the sweep was once done before the
    # signal was handled)
    if kind == "sweep":
        spec, ids = sweep_spec(points_per_law=20), list(range(40))
    else:
        spec, ids = tune_spec(trials=24), ["baseline", *range(24)]
        spec.update(duration=0.5, metric={"window": [0.2, 0.5]})
    path = write(tmp_path, kind, spec)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "adaptive_control_ros.studies", str(path), "--out", str(out),
               "--scheduler", engine.cluster.scheduler_address, "--no-confirm"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        wait_for(lambda: (out / "trials.jsonl").is_file() and len(records(out)) >= 1, 120,
                 "a first point recorded")
        proc.send_signal(signal.SIGINT)
        text = proc.communicate(timeout=120)[0]
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 130, text
    kept = records(out)
    assert 1 <= len(kept) < len(ids), text
    assert "--resume" in text
    resumed = subprocess.run(command + ["--resume"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    final = records(out)
    assert final[: len(kept)] == kept  # finished points kept as they were
    assert sorted(final_ids := [r["trial"] for r in final], key=str) == sorted(ids, key=str)
    assert len(final_ids) == len(ids)  # each point once
    if kind == "tune":  # every Optuna trial finished, told from its record
        import optuna
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        study = optuna.load_study(study_name="tiny_tune", storage=JournalStorage(
            JournalFileBackend(str(out / "optuna.journal"))))
        assert len(study.trials) == 24 and all(t.state.is_finished() for t in study.trials)
        by_id = {r["trial"]: r for r in final}
        assert all(by_id[t.number]["objective"] == t.value for t in study.trials
                   if t.state == optuna.trial.TrialState.COMPLETE)


# -- a real cluster on loopback ---------------------------------------------------------------
def make_certificates(where: Path) -> dict:
    """A CA and two certificates it signs (the cluster's, the client's), by the openssl CLI;
    {"ca", "cluster": (cert, key), "client": (cert, key), "stranger": a self-signed pair}."""
    where.mkdir()

    def openssl(*args: str) -> None:
        subprocess.run(["openssl", *args], cwd=where, check=True, capture_output=True)

    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-days", "1"]
    openssl("req", "-x509", *ec, "-keyout", "ca.key", "-out", "ca.pem", "-subj", "/CN=study-test-ca")
    (where / "leaf.ext").write_text("basicConstraints=CA:FALSE\nsubjectAltName=IP:127.0.0.1\n"
                                    "extendedKeyUsage=serverAuth,clientAuth\n")
    for name in ("cluster", "client"):
        openssl("req", *ec, "-keyout", f"{name}.key", "-out", f"{name}.csr", "-subj", f"/CN={name}")
        openssl("x509", "-req", "-in", f"{name}.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
                "-CAcreateserial", "-out", f"{name}.pem", "-days", "1", "-extfile", "leaf.ext")
    openssl("req", "-x509", *ec, "-keyout", "stranger.key", "-out", "stranger.pem",
            "-subj", "/CN=stranger")
    return {"ca": str(where / "ca.pem"),
            **{n: (str(where / f"{n}.pem"), str(where / f"{n}.key"))
               for n in ("cluster", "client", "stranger")}}


def tls_refused(host: str, port: int, ca: str, cert: Optional[tuple]) -> bool:
    """Whether the TLS server at host:port closes a connection of this client certificate
    (None: none) before it sends anything: the handshake (TLS 1.2) or the first read (TLS 1.3,
    the server's alert) fails. A server that accepted the client would wait for its first
    message: the read times out, and this returns False."""
    context = ssl.create_default_context(cafile=ca)
    context.check_hostname = False  # the cluster's certificate names 127.0.0.1 as an IP
    if cert is not None:
        context.load_cert_chain(*cert)
    with socket.create_connection((host, port), timeout=30) as raw:
        try:
            with context.wrap_socket(raw) as conn:
                return conn.recv(1) == b""
        except (ssl.SSLError, ConnectionResetError):
            return True
        except socket.timeout:
            return False


@pytest.fixture(scope="module")
def tls_cluster(tmp_path_factory):
    """`dask scheduler` and two `dask worker` processes (worker-a, worker-b) on 127.0.0.1 that
    speak TLS only and require certificates of the test's CA (make_certificates); yields
    {"address", "workers": {name: address}, "procs": {name: Popen}, "tls": certificates}.
    Every process is stopped and waited for after the module (the killed-worker test, which
    kills one, comes last)."""
    from distributed import Client
    from distributed.security import Security

    from msgs_schema.testing import require_isolated_network

    require_isolated_network()
    where = tmp_path_factory.mktemp("cluster")
    tls = make_certificates(where / "certs")
    dask = str(Path(sys.executable).with_name("dask"))
    scheduler_file = where / "scheduler.json"
    certs = ["--tls-ca-file", tls["ca"], "--tls-cert", tls["cluster"][0], "--tls-key", tls["cluster"][1]]
    logs = {name: (where / f"{name}.log").open("w") for name in ("scheduler", "a", "b")}
    procs = {"scheduler": subprocess.Popen(
        [dask, "scheduler", "--host", "tls://127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(scheduler_file), *certs],
        stdout=logs["scheduler"], stderr=subprocess.STDOUT)}
    try:
        for name in ("a", "b"):  # they wait for the scheduler file
            procs[name] = subprocess.Popen(
                [dask, "worker", "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1",
                 "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", f"worker-{name}",
                 *certs], stdout=logs[name], stderr=subprocess.STDOUT)
        wait_for(lambda: scheduler_file.is_file() and scheduler_file.read_text().rstrip().endswith("}"),
                 120, "the scheduler file written")
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tls://127.0.0.1:"), address
        security = Security(tls_ca_file=tls["ca"], tls_client_cert=tls["client"][0],
                            tls_client_key=tls["client"][1], require_encryption=True)
        with Client(address, timeout=60, security=security) as client:
            wait_for(lambda: len(client.scheduler_info()["workers"]) == 2, 120, "two workers registered")
            workers = {w["name"]: a for a, w in client.scheduler_info()["workers"].items()}
        assert all(a.startswith("tls://127.0.0.1:") for a in workers.values()), workers
        yield {"address": address, "workers": workers, "procs": procs, "tls": tls}
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
        for f in logs.values():
            f.close()


def tls_options(tls: dict) -> list[str]:
    return ["--tls-ca-file", tls["ca"], "--tls-cert", tls["client"][0], "--tls-key", tls["client"][1]]


@pytest.mark.ros
def test_tls_scheduler_runs_a_sweep_with_certificates_and_refuses_without(tmp_path, tls_cluster,
                                                                         capsys):
    """study.sh's --tls-* run a sweep on the TLS cluster; without them the study stops before
    anything runs (no study directory), and the scheduler closes a TLS connection without a
    client certificate or with one of another CA before any message is exchanged."""
    address, tls = tls_cluster["address"], tls_cluster["tls"]
    spec = sweep_spec(points_per_law=2, duration=0.3)
    spec["sweep"].pop("random")
    path = str(write(tmp_path, "sweep", spec))
    assert study_main([path, "--scheduler", address, "--out", str(tmp_path / "refused")]) == 2
    stderr = capsys.readouterr().err
    assert f"cannot connect to the scheduler {address}" in stderr and "--tls-ca-file" in stderr, stderr
    assert not (tmp_path / "refused").exists()
    host, port = address.removeprefix("tls://").rsplit(":", 1)
    for cert in (None, tls["stranger"]):  # no client certificate; one of another CA
        assert tls_refused(host, int(port), tls["ca"], cert), cert
    assert study_main([path, "--scheduler", address, "--out", str(tmp_path / "out"),
                       *tls_options(tls)]) == 0
    rows = records(tmp_path / "out")
    assert sorted(r["trial"] for r in rows) == list(range(4)), rows
    assert all(r["status"] == "ok" for r in rows), rows
    assert {r["worker"] for r in rows} <= set(tls_cluster["workers"].values()), rows


@pytest.mark.ros
def test_external_cluster_sweep_survives_a_killed_worker(tmp_path, tls_cluster):
    """Kills one of the module's cluster workers: last of the module."""
    address, workers, procs = (tls_cluster[k] for k in ("address", "workers", "procs"))
    out = tmp_path / "out"
    path = write(tmp_path, "sweep", sweep_spec(points_per_law=6))
    study = subprocess.Popen([sys.executable, "-m", "adaptive_control_ros.studies", str(path),
                              "--out", str(out), "--scheduler", address, *tls_options(tls_cluster["tls"])],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        wait_for(lambda: (out / "trials.jsonl").is_file() and len(records(out)) >= 1, 120,
                 "a first point recorded")
        victim = next(n for n, a in workers.items() if a == records(out)[0]["worker"])
        procs[victim.split("-")[1]].kill()
        at_kill = len(records(out))
        text = study.communicate(timeout=300)[0]
        assert study.returncode == 0, text
    finally:
        if study.poll() is None:
            study.kill()
            study.wait()
    rows = records(out)
    assert sorted(r["trial"] for r in rows) == list(range(12)) and len(rows) == 12
    assert all(r["status"] == "ok" for r in rows), rows
    assert {r["worker"] for r in rows} <= set(workers.values())
    assert at_kill < 12, "the sweep finished before the worker was killed"
    survivor = next(a for n, a in workers.items() if n != victim)
    assert all(r["worker"] == survivor for r in rows[at_kill + 1:]), rows  # after the kill
