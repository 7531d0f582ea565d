"""``runner=dask`` faults (issue #26): a scheduler that does not answer is named as such
(exit 5, one line; it was "cannot write the results: Timed out trying to connect", exit 1),
and a run whose cases are all cached contacts no scheduler and says so (stderr, run.log and a
comment in config.yaml). Dask's connect timeout is shortened for the test through its own
configuration (``distributed.comm.timeouts.connect``). Both runs by the command line's
``main()`` in this process (:func:`tests.pipeline.conftest.cli`: a Dask run's command line, its
line and exit code; a process costs ~2.5 CPU-s in imports)."""

from __future__ import annotations

import socket

import dask
import pytest
from omegaconf import OmegaConf

from pipeline.run import execute
from tests.pipeline.conftest import cli, spec_for

FEW = ["sweep=speed", "sweep.v0_norm.num=5", "runner.progress=false"]


def _closed_port() -> int:
    """A local TCP port nobody listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_an_unreachable_scheduler_is_named_exit_5_and_a_cached_run_contacts_none(tmp_path):
    with dask.config.set({"distributed.comm.timeouts.connect": "2s"}):
        _unreachable_then_cached(tmp_path)


def _unreachable_then_cached(tmp_path):
    address = f"tcp://127.0.0.1:{_closed_port()}"
    dask = ["runner=dask", f"runner.address={address}"]
    args = [f"results_dir={tmp_path}", "name=d", *FEW]
    proc = cli([*args, *dask])
    assert proc.returncode == 5, proc.stderr
    (line,) = proc.stderr.strip().splitlines()[-1:]
    assert line.startswith(f"shipstudy: cannot reach the Dask scheduler at {address} (")
    assert "nothing was solved" in line and "cannot write" not in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "d" / "summary.parquet").exists()
    # solved here (in process: the command line's own path), then the same cases "on Dask"
    # through the command line: all cached, no scheduler needed
    assert execute(spec_for([*args, "runner.n_jobs=1"])) == 0
    again = cli([*args, *dask])
    assert again.returncode == 0, again.stderr
    assert f"every case is in the cache: no Dask scheduler contacted ({address})" in again.stderr
    log = (tmp_path / "d" / "run.log").read_text()
    assert "no Dask scheduler contacted" in log
    # config.yaml keeps the config asked for (runner: dask), and says it was not followed
    config = (tmp_path / "d" / "config.yaml").read_text()
    assert "backend: dask" in config
    assert f"# every case was in the cache: no Dask scheduler contacted ({address})" in config
    assert OmegaConf.create(config).runner.address == address  # still reads as the config
