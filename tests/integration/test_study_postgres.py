"""A study on PostgreSQL, the storage for several machines.

Uses the server at ``CRAWLERGRIP_TEST_POSTGRES_URL`` when set; otherwise starts
a throw-away cluster with ``initdb``/``pg_ctl`` (PATH or
/usr/lib/postgresql/*/bin) on a free local port, as the ``postgres`` user when
run as root (initdb refuses root). Skips when neither is possible or when
psycopg2 is missing.
"""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
import time
import uuid

import optuna
import pytest

from analysis.study import AnalyticObjective, open_study, optimize

S = optuna.trial.TrialState


def _pg_bin(name: str) -> str | None:
    found = shutil.which(name)
    if found:
        return found
    cands = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"))
    return cands[-1] if cands else None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def pg_url():
    pytest.importorskip("psycopg2")
    url = os.environ.get("CRAWLERGRIP_TEST_POSTGRES_URL")
    if url:
        yield url
        return
    initdb, pg_ctl = _pg_bin("initdb"), _pg_bin("pg_ctl")
    if not (initdb and pg_ctl):
        pytest.skip("no PostgreSQL server: set CRAWLERGRIP_TEST_POSTGRES_URL or install initdb/pg_ctl")
    prefix: list[str] = []
    owner = None
    if os.geteuid() == 0:
        try:
            owner = pwd.getpwnam("postgres")
        except KeyError:
            pytest.skip("running as root and there is no 'postgres' user for initdb")
        prefix = ["runuser", "-u", "postgres", "--"]
    base = tempfile.mkdtemp(prefix="crawlergrip-pg-")
    data, sock = os.path.join(base, "data"), os.path.join(base, "sock")
    os.mkdir(sock)
    if owner is not None:
        for p in (base, sock):
            os.chown(p, owner.pw_uid, owner.pw_gid)
    port = _free_port()
    run = lambda *a: subprocess.run([*prefix, *a], check=True, capture_output=True, text=True)  # noqa: E731
    try:
        run(initdb, "-D", data, "-U", "crawlergrip", "--auth=trust", "-E", "UTF8")
        run(
            pg_ctl,
            "-D",
            data,
            "-l",
            os.path.join(base, "log"),
            "-w",
            "-t",
            "60",
            "-o",
            f"-p {port} -k {sock} -c listen_addresses=127.0.0.1 -c fsync=off",
            "start",
        )
    except subprocess.CalledProcessError as e:
        shutil.rmtree(base, ignore_errors=True)
        pytest.skip(f"could not start PostgreSQL: {e.stderr.strip()[:200]}")
    try:
        yield f"postgresql://crawlergrip@127.0.0.1:{port}/postgres"
    finally:
        subprocess.run([*prefix, pg_ctl, "-D", data, "-m", "immediate", "stop"], capture_output=True)
        shutil.rmtree(base, ignore_errors=True)


@pytest.mark.slow
def test_postgres_two_workers_no_duplicates(pg_url):
    name = f"pg-{uuid.uuid4().hex[:8]}"
    s = optimize(
        name,
        pg_url,
        n_trials=10,
        workers=2,
        objective=AnalyticObjective(delay_s=0.05),
        prune_infeasible=False,
        heartbeat_interval=2,
    )
    trials = open_study(name, pg_url).get_trials(deepcopy=False)
    assert sorted(t.number for t in trials) == list(range(len(trials)))
    assert s.n_complete == 10
    assert all(t.state == S.COMPLETE or t.user_attrs.get("surplus") for t in trials)
    # a second "machine" joins and extends the same study
    s2 = optimize(name, pg_url, n_trials=13, objective=AnalyticObjective(), prune_infeasible=False)
    assert s2.n_complete == 13


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:Heartbeat of storage")
def test_postgres_lost_trial_failed_by_heartbeat(pg_url):
    name = f"pg-hb-{uuid.uuid4().hex[:8]}"
    study = open_study(name, pg_url, create=True, heartbeat_interval=1, grace_period=2)
    optimize(name, pg_url, n_trials=2, objective=AnalyticObjective(), prune_infeasible=False)
    # a trial whose worker vanished: RUNNING with a heartbeat that stops
    trial = study.ask()
    study._storage.record_heartbeat(trial._trial_id)
    time.sleep(3)
    s = optimize(
        name,
        pg_url,
        n_trials=3,
        objective=AnalyticObjective(),
        prune_infeasible=False,
        heartbeat_interval=1,
        grace_period=2,
    )
    assert study._storage.get_trial(trial._trial_id).state == S.FAIL
    assert s.n_complete == 3
