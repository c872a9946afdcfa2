"""Campaigns on a TLS-secured Dask cluster: certificates from flags or Dask's configuration.

A throwaway CA and certificate are made with the openssl command line (the venv has no
`cryptography`); the test is skipped, saying so, when neither is available.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
import shutil
import subprocess

import pytest
from vfo_avoid_ros.app.cli import main
from vfo_avoid_ros.app.cluster import ClusterError, connect, security_for, TlsFiles

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def _openssl(*args: str, cwd: Path) -> None:
    subprocess.run(['openssl', *args], cwd=cwd, check=True, capture_output=True, timeout=60)


def make_pki(folder: Path, name: str) -> TlsFiles:
    """Make a CA and one certificate it signed (for scheduler, worker and client alike)."""
    if shutil.which('openssl') is None:
        if importlib.util.find_spec('cryptography') is None:
            pytest.skip('neither the openssl command nor the cryptography package: no '
                        'certificates for a TLS cluster')
        pytest.skip('no openssl command (a cryptography-based generator is not written)')
    folder.mkdir(parents=True)
    _openssl('req', '-x509', '-newkey', 'rsa:2048', '-nodes', '-keyout', 'ca.key', '-out',
             'ca.pem', '-days', '1', '-subj', f'/CN={name}-ca', cwd=folder)
    _openssl('req', '-newkey', 'rsa:2048', '-nodes', '-keyout', 'node.key', '-out',
             'node.csr', '-subj', '/CN=localhost', cwd=folder)
    (folder / 'san.ext').write_text('subjectAltName=DNS:localhost,IP:127.0.0.1\n')
    _openssl('x509', '-req', '-in', 'node.csr', '-CA', 'ca.pem', '-CAkey', 'ca.key',
             '-CAcreateserial', '-out', 'node.pem', '-days', '1', '-extfile', 'san.ext',
             cwd=folder)
    return TlsFiles(str(folder / 'ca.pem'), str(folder / 'node.pem'), str(folder / 'node.key'))


@pytest.fixture(scope='module')
def tls_cluster(tmp_path_factory):
    from distributed import LocalCluster
    from distributed.security import Security

    files = make_pki(tmp_path_factory.mktemp('pki') / 'good', 'good')
    security = Security(tls_ca_file=files.ca_file, tls_scheduler_cert=files.cert,
                        tls_scheduler_key=files.key, tls_worker_cert=files.cert,
                        tls_worker_key=files.key, tls_client_cert=files.cert,
                        tls_client_key=files.key, require_encryption=True)
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                           protocol='tls://', security=security, dashboard_address=None)
    try:
        yield cluster, files
    finally:
        cluster.close()


def test_a_client_with_the_cluster_certificates_runs_tasks(tls_cluster):
    cluster, files = tls_cluster
    address = cluster.scheduler_address
    assert address.startswith('tls://')
    client = connect(address, security_for(address, files))
    try:
        assert client.submit(sum, [1, 2, 3]).result(timeout=60) == 6
    finally:
        client.close()


def test_certificates_from_dask_configuration(tls_cluster):
    import dask

    cluster, files = tls_cluster
    with dask.config.set({'distributed.comm.tls.ca-file': files.ca_file,
                          'distributed.comm.tls.client.cert': files.cert,
                          'distributed.comm.tls.client.key': files.key}):
        security = security_for(cluster.scheduler_address, TlsFiles())
    client = connect(cluster.scheduler_address, security)
    try:
        assert client.submit(max, [4, 5]).result(timeout=60) == 5
    finally:
        client.close()


def test_no_or_foreign_certificates_are_refused(tls_cluster, tmp_path):
    cluster, _ = tls_cluster
    address = cluster.scheduler_address
    with pytest.raises(ClusterError, match='needs a CA'):
        security_for(address, TlsFiles())
    with pytest.raises(ClusterError, match='not tls://'):
        security_for(address.replace('tls://', 'tcp://'), TlsFiles('ca.pem'))
    rogue = make_pki(tmp_path / 'rogue', 'rogue')
    with pytest.raises(ClusterError, match='cannot reach'):
        connect(address, security_for(address, rogue), timeout=5.0)


def test_campaign_on_the_tls_cluster_from_the_cli(tls_cluster, tmp_path, capsys):
    cluster, files = tls_cluster
    campaign = sorted((CONFIG / 'campaigns').glob('montecarlo.yaml'))[0]
    out = tmp_path / 'campaign'
    flags = ['--tls-ca-file', files.ca_file, '--tls-cert', files.cert, '--tls-key', files.key]
    assert main(['campaign', str(campaign), '--out', str(out), '--scenes', '1',
                 '--scheduler', cluster.scheduler_address, *flags]) == 0
    assert (out / 'results.csv').exists()
    capsys.readouterr()
    assert main(['campaign', str(campaign), '--out', str(tmp_path / 'plain'), '--scenes',
                 '1', '--scheduler', cluster.scheduler_address]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and '--tls-ca-file' in err
