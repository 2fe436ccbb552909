"""Studies on Dask: a two-worker LocalCluster gives exactly the serial table; addresses that
lead nowhere are clear errors naming the address."""

from __future__ import annotations

import socket

import pandas as pd
import pytest

import pinmm
from pinmm.errors import InputError
from pinmm.road import ISO8608Road
from pinmm.studies import Study
from pinmm.studies.executors import connect

distributed = pytest.importorskip("distributed")


def study():
    return Study(pinmm.example_task(1), grid={"v": [0.2, 0.5], "seed": [0, 3], "k1": [1200.0]},
                 road=ISO8608Road("C"), t_end=2.0, window=1.0,
                 outputs=["amplitude:y", "rms:psi", "min:load_margin", "airborne_time",
                          "lift_offs"])


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    c = distributed.Client(cluster, set_as_default=False)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


@pytest.fixture(scope="module")
def serial():
    return study().run("serial", progress=False)


def test_dask_client_gives_the_serial_table(client, serial):
    pd.testing.assert_frame_equal(study().run(client, progress=False), serial)


def test_scheduler_address_gives_the_serial_table_and_resumes(client, serial, tmp_path):
    path = tmp_path / "study.csv"
    s = study()
    pd.testing.assert_frame_equal(s.run(client.scheduler.address, path=path, progress=False),
                                  serial)
    assert s.last_run.computed == 4
    lines = path.read_text().split("\n")
    path.write_text("\n".join(lines[:2]) + "\n")  # the header and one row left
    pd.testing.assert_frame_equal(s.run(client, path=path, progress=False), serial)
    assert s.last_run.resumed == 1 and s.last_run.computed == 3


def _closed_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_unreachable_scheduler_is_an_error_naming_the_address(tmp_path):
    address = f"tcp://127.0.0.1:{_closed_port()}"
    with pytest.raises(InputError, match=f"cannot reach the Dask scheduler at {address}"):
        connect(address)
    with pytest.raises(InputError, match=address):
        study().run(address, path=tmp_path / "s.csv", progress=False)
    assert not (tmp_path / "s.csv").exists()


def test_a_service_that_is_not_a_scheduler_is_refused():
    with socket.socket() as srv:
        srv.bind(("127.0.0.1", 0))
        srv.listen()
        address = f"tcp://127.0.0.1:{srv.getsockname()[1]}"
        with pytest.raises(InputError, match=f"{address}.*not a Dask scheduler"):
            connect(address, timeout=1.0)


@pytest.mark.parametrize("address", ["127.0.0.1:8786", "tcp://", "tcp://host", "http://h:1"])
def test_malformed_addresses(address):
    with pytest.raises(InputError, match="scheduler address|executor"):
        connect(address)
