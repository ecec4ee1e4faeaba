"""End-to-end tests of the design service: real modeshaperd, modeshaper-plant and CLI processes
on loopback, one private DDS domain per run. Run with tests/e2e/run.sh."""
import json
import os
import signal
import subprocess
import sys
import time
import traceback

from harness import CLI, EXAMPLES, PLANT, SERVER, Env, http_get, metric, same_result, strip_volatile, wait_for

CAVITY = os.path.join(EXAMPLES, "specify_cavity.json")


def long_job(tag=0, states=16, duration=2500.0):
    """A simulate job that runs for seconds (5e6 exact samples of a chain of oscillators at the
    default duration), long enough to be cancelled or interrupted; `tag` makes otherwise equal
    jobs distinct."""
    n = states
    a = [0.0] * (n * n)
    for i in range(0, n, 2):
        w = 1.0 + 0.1 * i
        a[i * n + i + 1] = 1.0
        a[(i + 1) * n + i] = -w * w
        a[(i + 1) * n + i + 1] = -0.01
    b = [0.0] * n
    b[n - 1] = 1.0
    return {"kind": "simulate", "spec": {
        "system": {"a": {"rows": n, "cols": n, "data": a}, "b": {"rows": n, "cols": 1, "data": b}},
        "forcing": [{"omega": 0.7 + 0.001 * tag, "amplitude": [1.0]}],
        "duration": duration, "sample_rate": 2000.0, "max_output_samples": 100}}


def endless_job():
    """A Monte Carlo optimize study of 100,000 pattern-search trials on one thread: CPU-bound
    for far longer than any test waits (minutes even at a few ms per trial), small in memory."""
    with open(os.path.join(EXAMPLES, "optimize_pendulum_strict_pattern.json")) as f:
        job = json.load(f)
    job["spec"]["starts"] = {"random": 100000}
    job.setdefault("options", {})["threads"] = 1
    return job


def small_job(damping=0.001):
    with open(CAVITY) as f:
        job = json.load(f)
    job["spec"]["damping_ratio"] = damping
    job["spec"].pop("simulate", None)
    return job


def submit(env, job_path, *extra, timeout=60):
    r = env.cli("submit", job_path, "--compact", *extra, timeout=timeout)
    doc = json.loads(r.stdout) if r.stdout.strip() else None
    return r.returncode, doc, r.stderr


def error_of(doc):
    return (doc["error"]["code"], doc["error"]["path"])


def test_results_are_identical_to_modeshaper_run(env):
    env.server("s1")
    rc, remote, err = submit(env, CAVITY)
    assert rc == 0, (rc, err)
    local = json.loads(env.cli("run", CAVITY, "--compact").stdout)
    assert remote["status"] == "ok"
    diff = same_result(strip_volatile(remote), strip_volatile(local))
    assert diff is None, diff


def test_submit_with_report_renders_the_result(env):
    env.server("s1")
    out = os.path.join(env.dir, "report")
    r = env.cli("submit", CAVITY, "--report", out, timeout=120)
    assert r.returncode == 0, r.stderr
    result = json.load(open(os.path.join(out, "result.json")))
    assert result["status"] == "ok"
    page = open(os.path.join(out, "index.html")).read()
    pngs = [f for f in os.listdir(out) if f.endswith(".png")]
    assert pngs and all(f in page for f in pngs), pngs


RECORDED = os.path.join(EXAMPLES, "inverse_dynamics_recorded_files.json")


def test_submit_resolves_file_references_like_run(env):
    # The CLI resolves csv_file / json_file references relative to the job file before the
    # request is written: the server sees data only, and the result equals the local run.
    env.server("s1")
    rc, remote, err = submit(env, RECORDED)
    assert rc == 0, (rc, err)
    assert remote["status"] == "ok", remote.get("error")
    local = json.loads(env.cli("run", RECORDED, "--compact").stdout)
    diff = same_result(strip_volatile(remote), strip_volatile(local))
    assert diff is None, diff
    # A reference to a missing file is refused by the CLI at its field, before anything is sent.
    with open(RECORDED) as f:
        job = json.load(f)
    trial = job["spec"]["trial"]
    for ref in trial.values():  # the other references stay valid (absolute paths)
        if isinstance(ref, dict):
            for k in ("csv_file", "json_file"):
                if k in ref:
                    ref[k] = os.path.join(EXAMPLES, ref[k])
    trial["markers"]["csv_file"] = "no_such_dir/markers.csv"
    broken = env.write("broken_refs.json", job)
    rc, doc, err = submit(env, broken)
    assert rc != 0
    text = (json.dumps(doc) if doc else "") + err
    assert "markers" in text and "no_such_dir/markers.csv" in text, text


def test_two_concurrent_clients_each_get_their_own_result(env):
    env.server("s1", workers=2)
    jobs = [env.write(f"job{i}.json", small_job(0.001 * (i + 1))) for i in range(2)]
    procs = [env.spawn([CLI, "submit", j, "--compact"]) for j in jobs]
    outs = [env.finish(p, 60) for p in procs]
    for p, (out, err), j in zip(procs, outs, jobs):
        assert p.returncode == 0, (p.returncode, out[:400], err)
        local = json.loads(env.cli("run", j, "--compact").stdout)
        diff = same_result(strip_volatile(json.loads(out)), strip_volatile(local))
        assert diff is None, diff
    a, b = (json.loads(o[0]) for o in outs)
    assert a["job_hash"] != b["job_hash"]


def test_every_invalid_request_gets_a_typed_error_and_others_still_run(env):
    srv = env.server("s1", max_request_bytes=65536)
    good = env.write("good.json", small_job())
    bad = {
        "malformed": (env.write("malformed.json", '{"kind": "specify", "spec": '), ("invalid_json", "/job_json")),
        "unknown_kind": (env.write("kind.json", {"kind": "levitate", "spec": {}}), ("unknown_kind", "/kind")),
        "schema": (env.write("schema.json", dict(small_job(), spec=dict(small_job()["spec"], period=-1.0))),
                   ("invalid_spec", "/spec/period")),
        "oversize": (env.write("big.json", dict(small_job(), padding="x" * 100000)), ("too_large", "/job_json")),
    }
    # The valid job runs while the invalid ones arrive.
    valid = env.spawn([CLI, "submit", good, "--compact"])
    for name, (path, want) in bad.items():
        rc, doc, err = submit(env, path)
        assert rc == 1, (name, rc, err)
        assert doc["status"] == "error" and error_of(doc) == want, (name, doc)
    rc, doc, err = submit(env, good, "--target", "nosuch", "--wait", "1")
    assert rc == 1 and error_of(doc) == ("unknown_target", "/target"), (rc, doc, err)
    out, err = env.finish(valid, 60)
    assert valid.returncode == 0 and json.loads(out)["status"] == "ok", err
    assert metric(srv.http, 'modeshaperd_rejected_total{code="too_large"}') == 1
    assert metric(srv.http, 'modeshaperd_rejected_total{code="invalid_json"}') == 1
    assert metric(srv.http, 'modeshaperd_jobs_total{state="failed"}') == 1  # the schema violation


def test_same_id_with_a_different_spec_is_a_conflict(env):
    env.server("s1")
    job_id = "11" * 16
    a = env.write("a.json", small_job(0.001))
    b = env.write("b.json", small_job(0.002))
    assert submit(env, a, "--id", job_id)[0] == 0
    rc, doc, _ = submit(env, b, "--id", job_id)
    assert rc == 1 and error_of(doc) == ("conflict", "/job_id"), doc
    # The same client id too (a restarted client): the first job's answer, still on the bus
    # (TRANSIENT_LOCAL) and passing the client's filter, is not taken as the second's.
    job_id = "12" * 16
    assert submit(env, a, "--id", job_id, "--client-id", "restarted")[0] == 0
    rc, doc, _ = submit(env, b, "--id", job_id, "--client-id", "restarted")
    assert rc == 1 and error_of(doc) == ("conflict", "/job_id"), doc


def test_resubmission_after_client_restart_returns_the_stored_result(env):
    srv = env.server("s1")
    job_id = "22" * 16
    path = env.write("job.json", small_job())
    rc, first, _ = submit(env, path, "--id", job_id)
    assert rc == 0
    r = env.cli("submit", path, "--id", job_id, "--summary", "--out", env.path("again.json"))
    # The answer is the stored result: either the durable sample the bus still holds or the
    # server's answer from its job store; the job ran once either way.
    assert r.returncode == 0 and "state      succeeded" in r.stdout, r.stdout
    with open(env.path("again.json")) as f:
        assert json.load(f) == first
    assert metric(srv.http, "modeshaperd_store_hits_total") == 1
    assert metric(srv.http, 'modeshaperd_jobs_total{state="succeeded"}') == 1  # computed once


def test_late_joining_client_still_gets_its_result(env):
    env.server("s1")
    job_id = "33" * 16
    path = env.write("job.json", long_job(1, states=2))
    rc, doc, _ = submit(env, path, "--id", job_id, "--timeout", "0.05")
    assert rc == 3 and error_of(doc)[0] == "timeout", doc  # gave up before the answer
    r = env.cli("status", job_id, "--wait", "30", "--compact")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["status"] == "ok"


def test_bus_retention_by_writer_generations_and_the_store_answers_older_jobs(env):
    # bus_retention_jobs = 5 answers per writer generation. Generation 0 holds jobs 0-4,
    # 1 jobs 5-9, 2 the rest. Generation 0 is deleted (its DDS instances with it) once 5
    # answers came after it and 1 s passed; a late joiner then reads only the newer jobs, and a
    # resubmission of an older id is answered from the store (published again, not recomputed).
    srv = env.server("s1", bus_retention_jobs=5)
    path = env.write("job.json", small_job())
    ids = [f"{0x40 + i:02x}" * 16 for i in range(12)]
    first = {}
    for job_id in ids:
        rc, doc, err = submit(env, path, "--id", job_id)
        assert rc == 0, err
        first[job_id] = doc
    wait_for(lambda: metric(srv.http, "modeshaperd_bus_released_total") == 5, 30, "generation 0 deleted")
    assert metric(srv.http, "modeshaperd_bus_rotations_total") == 2
    assert metric(srv.http, "modeshaperd_bus_retired_writer_generations") == 1
    assert metric(srv.http, "modeshaperd_bus_retained_jobs") == 7
    # A retired generation (job 5) and the current one (job 11) still serve late joiners.
    for job_id in (ids[5], ids[11]):
        r = env.cli("status", job_id, "--wait", "30", "--compact")
        assert r.returncode == 0 and json.loads(r.stdout) == first[job_id], (job_id, r.returncode, r.stdout, r.stderr)
    # Deleted with generation 0: nothing on the bus (a kept sample would arrive within
    # milliseconds of matching).
    r = env.cli("status", ids[0], "--wait", "3", "--compact")
    assert r.returncode != 0 and "no server knows job" in r.stderr, (r.returncode, r.stdout, r.stderr)
    # Resubmitted: the stored result, not recomputed, and on the bus again.
    rc, doc, err = submit(env, path, "--id", ids[0])
    assert rc == 0 and doc == first[ids[0]], (rc, doc, err)
    assert metric(srv.http, "modeshaperd_store_hits_total") == 1
    assert metric(srv.http, 'modeshaperd_jobs_total{state="succeeded"}') == 12  # each computed once
    r = env.cli("status", ids[0], "--wait", "30", "--compact")
    assert r.returncode == 0 and json.loads(r.stdout) == first[ids[0]], (r.returncode, r.stdout, r.stderr)
    # Two more answers fill generation 2: it retires, and generation 1 (5 answers after it) goes.
    for job_id in ("4e" * 16, "4f" * 16):
        rc, doc, err = submit(env, path, "--id", job_id)
        assert rc == 0 and doc["status"] == "ok", err
    wait_for(lambda: metric(srv.http, "modeshaperd_bus_released_total") == 10, 30, "generation 1 deleted")
    assert metric(srv.http, "modeshaperd_bus_rotations_total") == 3
    r = env.cli("status", ids[5], "--wait", "3", "--compact")
    assert r.returncode != 0 and "no server knows job" in r.stderr, (r.returncode, r.stdout, r.stderr)
    assert json.loads(http_get(srv.http, "/healthz"))["status"] == "serving"
    assert srv.poll() is None


def test_store_retention_prunes_the_oldest_finished_jobs(env):
    # store_retention_jobs = 8 (4 x bus_retention_jobs = 2, the least allowed): of 14 jobs the
    # store keeps the newest 8. An id it pruned is new again: resubmitted with another spec it
    # runs (not a conflict, not from the store); a kept id with another spec is still a conflict.
    srv = env.server("s1", bus_retention_jobs=2, republish_limit=2, store_retention_jobs=8)
    a = env.write("a.json", small_job(0.001))
    b = env.write("b.json", small_job(0.002))
    ids = [f"{0x60 + i:02x}" * 16 for i in range(14)]
    for job_id in ids:
        rc, doc, err = submit(env, a, "--id", job_id)
        assert rc == 0 and doc["status"] == "ok", err
    wait_for(lambda: metric(srv.http, "modeshaperd_store_pruned_total") == 6, 30, "6 jobs pruned from the store")
    # Jobs 0-5 are off the bus too (their writer generations deleted), so nothing can answer
    # for them but a new run.
    wait_for(lambda: metric(srv.http, "modeshaperd_bus_released_total") >= 6, 30, "jobs 0-5 released from the bus")
    rc, doc, err = submit(env, b, "--id", ids[0])
    assert rc == 0 and doc["status"] == "ok", (rc, doc, err)
    local = json.loads(env.cli("run", b, "--compact").stdout)
    assert same_result(strip_volatile(doc), strip_volatile(local)) is None  # the new spec's result
    assert metric(srv.http, "modeshaperd_store_hits_total") == 0
    assert metric(srv.http, 'modeshaperd_jobs_total{state="succeeded"}') == 15
    rc, doc, _ = submit(env, b, "--id", ids[13])
    assert rc == 1 and error_of(doc) == ("conflict", "/job_id"), doc
    assert srv.poll() is None


def test_cancel_of_a_running_job(env):
    srv = env.server("s1")
    job_id = "44" * 16
    path = env.write("endless.json", endless_job())
    p = env.spawn([CLI, "submit", path, "--id", job_id, "--compact"])
    wait_for(lambda: metric(srv.http, "modeshaperd_running_jobs") == 1, 20, "the job to run")
    started = time.time()
    r = env.cli("cancel", job_id, "--wait", "10")
    assert r.returncode == 0 and "cancel delivered" in r.stdout, (r.returncode, r.stdout, r.stderr)
    out, err = env.finish(p, 30)
    assert p.returncode == 1, (p.returncode, out[:400], err)
    assert error_of(json.loads(out))[0] == "cancelled"
    # Interrupted, not run to the end (which would take minutes).
    assert time.time() - started < 20, "cancel did not interrupt the job"
    assert metric(srv.http, 'modeshaperd_jobs_total{state="cancelled"}') == 1


def test_server_restart_mid_queue_loses_no_job(env):
    store = env.path("restart.db")
    srv = env.server("s1", store=store, workers=1)
    paths = [env.write(f"q{i}.json", long_job(10 + i, states=4)) for i in range(4)]
    clients = [env.spawn([CLI, "submit", p, "--id", f"{i + 1:02d}" * 16, "--compact", "--wait", "20",
                          "--retries", "5", "--timeout", "60"]) for i, p in enumerate(paths)]
    wait_for(lambda: (metric(srv.http, "modeshaperd_queue_depth") or 0) >= 2, 20, "a queue to form")
    srv.send_signal(signal.SIGKILL)
    srv.wait(10)
    time.sleep(1)
    env.server("s1", store=store, workers=2)
    for c in clients:
        out, err = env.finish(c, 120)
        assert c.returncode == 0, err
        assert json.loads(out)["status"] == "ok"


def test_sigterm_drains_and_an_interrupted_job_reruns_after_restart(env):
    store = env.path("drain.db")
    srv = env.server("s1", store=store, shutdown_grace_s=0.2)
    job_id = "55" * 16
    path = env.write("long.json", long_job(2, states=4))
    env.cli("submit", path, "--id", job_id, "--timeout", "0.1")
    wait_for(lambda: metric(srv.http, "modeshaperd_running_jobs") == 1, 20, "the job to run")
    srv.send_signal(signal.SIGTERM)
    assert srv.wait(20) == 0
    env.server("s1", store=store)
    r = env.cli("status", job_id, "--wait", "60", "--compact")
    assert r.returncode == 0 and json.loads(r.stdout)["status"] == "ok", r.stderr


def test_two_servers_share_a_domain_and_only_the_target_runs_a_job(env):
    a = env.server("alpha")
    b = env.server("beta")
    # Discovery of both servers can take more than a couple of seconds on a loaded machine:
    # list again (each listing waits 2 s for announcements) until both are there, for up to 60 s.
    seen = []

    def both_listed():
        r = env.cli("servers", "--wait", "2")
        seen.append(r.stdout)
        return "alpha" in r.stdout and "beta" in r.stdout

    wait_for(both_listed, 60, f"servers to list alpha and beta (last listing: {seen[-1:]})")
    path = env.write("job.json", small_job())
    assert submit(env, path, "--target", "beta")[0] == 0
    r = env.cli("submit", path, "--target", "beta", "--summary")
    assert r.returncode == 0 and "beta" in r.stdout
    assert metric(a.http, "modeshaperd_requests_total") == 0
    assert metric(b.http, "modeshaperd_requests_total") == 2


def test_a_full_queue_answers_busy(env):
    srv = env.server("s1", workers=1, queue_capacity=1)
    paths = [env.write(f"b{i}.json", long_job(20 + i, states=4)) for i in range(4)]
    procs = [env.spawn([CLI, "submit", p, "--compact", "--target", "s1"]) for p in paths]
    outs = [json.loads(env.finish(p, 60)[0]) for p in procs]
    busy = [o for o in outs if o.get("status") == "error" and o["error"]["code"] == "busy"]
    ok = [o for o in outs if o.get("status") == "ok"]
    assert len(busy) >= 1 and len(ok) >= 1 and len(busy) + len(ok) == 4, outs
    assert metric(srv.http, 'modeshaperd_rejected_total{code="busy"}') == len(busy)


def test_health_and_metrics_endpoints(env):
    srv = env.server("s1")
    health = json.loads(http_get(srv.http, "/healthz"))
    assert health["status"] == "serving" and health["server_id"] == "s1"
    text = http_get(srv.http, "/metrics")
    for name in ("modeshaperd_queue_depth", "modeshaperd_jobs_total", "modeshaperd_job_latency_seconds_bucket"):
        assert name in text, name
    assert http_get(srv.http, "/nothing") is None  # 404


def test_plant_runs_a_design_from_the_service(env):
    env.server("s1")
    rc, doc, _ = submit(env, CAVITY)
    assert rc == 0
    result = env.write("result.json", doc)
    plant = env.spawn([PLANT, "--plant-id", "p1", "--rate", "200"])
    for what in (["load", result], ["start"]):
        r = env.cli("plant", *what, "--plant", "p1", "--wait", "10")
        assert r.returncode == 0 and "delivered" in r.stdout, (what, r.returncode, r.stdout, r.stderr)
    r = env.cli("watch", "--plant", "p1", "--count", "20", "--timeout", "10")
    assert r.returncode == 0, (r.returncode, r.stdout[-400:], r.stderr)
    lines = [l for l in r.stdout.splitlines() if l.startswith("t=")]
    assert len(lines) == 20
    times = [float(l.split()[0][2:]) for l in lines]
    assert all(b > a for a, b in zip(times, times[1:])), times
    assert all(len(l.split("z=[")[1].rstrip("]").split()) == 6 for l in lines)
    plant.send_signal(signal.SIGTERM)
    assert plant.wait(10) == 0


CYCLONE = os.path.join(os.environ.get("MODESHAPER_BUILD", ""), "tests", "e2e-cyclone", "cyclone_client")


def cyclone(env, *args, timeout=60):
    return subprocess.run([CYCLONE, *args], env=env.vars, capture_output=True, text=True, timeout=timeout)


def test_cyclone_dds_client_submits_a_job_and_reads_statuses_results_and_plant_state(env):
    """Interoperability: an independent DDS implementation (Cyclone DDS, C, types generated by
    its own idlc from idl/modeshaper_bus.idl) discovers the Fast DDS server, submits a job,
    reads its statuses and result, and reads the plant's state stream."""
    assert os.path.exists(CYCLONE), "cyclone_client not built (is cyclonedds-dev installed?)"
    # Every state a status (no status delay), so that this small job has statuses to read.
    env.server("s1", status_delay_ms=0)
    r = cyclone(env, "servers", "--wait", "20")
    assert r.returncode == 0 and r.stdout.startswith("s1 version="), (r.returncode, r.stdout, r.stderr[-2000:])
    assert "simulate" in r.stdout
    job_id = "c7" * 16
    path = env.write("job.json", small_job())
    r = cyclone(env, "job", path, "--id", job_id, "--wait", "60", timeout=90)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    remote = json.loads(r.stdout)
    local = json.loads(env.cli("run", path, "--compact").stdout)
    diff = same_result(strip_volatile(remote), strip_volatile(local))
    assert diff is None, diff
    assert "status succeeded server=s1 client=cyclone-interop" in r.stderr, r.stderr[-2000:]
    assert "result outcome=ok server=s1 client=cyclone-interop" in r.stderr, r.stderr[-2000:]
    # The Fast DDS side sees the same keyed result on the bus.
    r = env.cli("status", job_id, "--wait", "10", "--compact")
    assert r.returncode == 0 and json.loads(r.stdout) == remote, r.stderr
    # An invalid job gets its typed error across implementations too.
    bad = env.write("bad.json", {"kind": "levitate", "spec": {}})
    r = cyclone(env, "job", bad, "--wait", "30")
    assert r.returncode == 1 and "error=unknown_kind" in r.stderr, (r.returncode, r.stderr[-2000:])
    # Plant state (best effort stream) read by Cyclone.
    design = env.write("design.json", {"system": {"a": {"rows": 2, "cols": 2, "data": [0.0, 1.0, -4.0, -0.2]},
                                                  "b": {"rows": 2, "cols": 1, "data": [0.0, 1.0]}},
                                       "forcing": [{"omega": 1.0, "amplitude": [1.0]}]})
    plant = env.spawn([PLANT, "--plant-id", "cy", "--rate", "200", "--design", design, "--start"])
    r = cyclone(env, "plant", "cy", "--count", "20", "--wait", "30")
    assert r.returncode == 0, (r.returncode, r.stdout[-400:], r.stderr[-2000:])
    lines = [l for l in r.stdout.splitlines() if l.startswith("t=")]
    assert len(lines) == 20, r.stdout
    seqs = [int(l.split()[1][4:]) for l in lines]
    times = [float(l.split()[0][2:]) for l in lines]
    assert all(b > a for a, b in zip(seqs, seqs[1:])) and all(b > a for a, b in zip(times, times[1:])), lines
    assert all("model=linear running=1" in l and len(l.split("z=[")[1].split("]")[0].split()) == 2 for l in lines), lines
    plant.send_signal(signal.SIGTERM)
    assert plant.wait(10) == 0


def test_a_job_answered_within_the_status_delay_publishes_its_result_alone(env):
    """A job answered within the status delay publishes no status, only its result (which holds
    its final state); a longer job has its running and final statuses. Read with Cyclone DDS,
    which sees the raw topics (the SDK's LookupStatus falls back to the result). The delay is
    200 ms here, not the default 5: a fresh server's first small job took 9 ms once."""
    assert os.path.exists(CYCLONE), "cyclone_client not built (is cyclonedds-dev installed?)"
    env.server("s1", status_delay_ms=200)
    fast = "d1" * 16
    r = cyclone(env, "job", env.write("fast.json", small_job()), "--id", fast, "--wait", "60", timeout=90)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    assert "result outcome=ok server=s1" in r.stderr, r.stderr[-2000:]
    assert not [l for l in r.stderr.splitlines() if l.startswith("status ")], r.stderr[-2000:]
    remote = json.loads(r.stdout)
    r = env.cli("status", fast, "--wait", "10", "--compact")
    assert r.returncode == 0 and json.loads(r.stdout) == remote, r.stderr
    # The SDK's LookupStatus takes the state (and the server) from the result.
    r = env.cli("cancel", fast, "--wait", "10")
    assert r.returncode == 0 and f"cancel delivered for {fast} to s1" in r.stdout, (r.stdout, r.stderr)
    slow = "d2" * 16
    r = cyclone(env, "job", env.write("slow.json", long_job(duration=1500.0)), "--id", slow, "--wait", "60", timeout=90)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    assert "status running server=s1" in r.stderr and "status succeeded server=s1" in r.stderr, r.stderr[-2000:]


def test_check_config_validates_without_starting(env):
    # --check-config resolves file, environment and flags like a start would, and starts
    # nothing: a good configuration prints its resolved form (exit 0), a bad field is named
    # (exit 2), from a flag, from the environment or from the file.
    store = env.path("never.db")
    r = subprocess.run([SERVER, "--check-config", "--store", store, "--store-retention-jobs", "0"], capture_output=True,
                       text=True, env=env.vars, timeout=30)
    assert r.returncode == 0 and "configuration ok" in r.stdout and "store_retention_jobs: 0" in r.stdout, (r.returncode, r.stdout, r.stderr)
    assert not os.path.exists(store), "the check opened the store"
    r = subprocess.run([SERVER, "--check-config", "--store-retention-jobs", "7"], capture_output=True, text=True, env=env.vars, timeout=30)
    assert r.returncode == 2 and "store_retention_jobs = 7" in r.stderr, (r.returncode, r.stderr)
    r = subprocess.run([SERVER, "--check-config"], capture_output=True, text=True, env={**env.vars, "MODESHAPERD_WORKERS": "0"}, timeout=30)
    assert r.returncode == 2 and "workers = 0" in r.stderr, (r.returncode, r.stderr)
    bad = env.write("bad.toml", "bus_retention_s = 0.5\n")
    r = subprocess.run([SERVER, "--check-config", "--config", bad], capture_output=True, text=True, env=env.vars, timeout=30)
    assert r.returncode == 2 and "bus_retention_s = 0.5" in r.stderr, (r.returncode, r.stderr)
    # Fast DDS' log level is read where the bus starts: a bad one stops the server and the CLI
    # with the variable named, before anything joins the domain.
    bad_log = {**env.vars, "MODESHAPER_DDS_LOG": "verbose"}
    r = subprocess.run([SERVER, "--store", store, "--http", "off"], capture_output=True, text=True, env=bad_log, timeout=30)
    assert r.returncode == 2 and "MODESHAPER_DDS_LOG must be error, warning or info, not 'verbose'" in r.stderr, (r.returncode, r.stderr)
    r = subprocess.run([CLI, "servers", "--wait", "0.2"], capture_output=True, text=True, env=bad_log, timeout=30)
    assert r.returncode != 0 and "MODESHAPER_DDS_LOG" in r.stderr, (r.returncode, r.stderr)


def test_deployment_files_are_valid(env):
    r = subprocess.run([sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)), "check_deploy.py")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr


TESTS = [v for k, v in list(globals().items()) if k.startswith("test_")]


def main():
    only = sys.argv[1:]
    failed = 0
    for t in TESTS:
        if only and not any(o in t.__name__ for o in only):
            continue
        env = Env()
        start = time.time()
        try:
            t(env)
            print(f"PASS {t.__name__} ({time.time() - start:.1f} s)", flush=True)
        except Exception:
            failed += 1
            print(f"FAIL {t.__name__} ({time.time() - start:.1f} s)\n{traceback.format_exc()}", flush=True)
            print("  logs in", env.dir)
        finally:
            env.cleanup()
    print("e2e:", "FAILED" if failed else "all passed", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
