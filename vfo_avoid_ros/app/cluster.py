"""A Dask client for ``vfo_avoid campaign --scheduler``, over TLS when asked.

A Dask scheduler runs whatever its clients submit, on its workers, and its clients
unpickle what comes back: an open ``tcp://`` scheduler lets anyone who can reach its
port run code on the workers (and, through the results, in the CLI). ``tls://``
addresses use Dask's security settings: mutual TLS with certificates of one CA, so that
only holders of a certificate signed by it connect (docs/campaigns_security.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional


class ClusterError(ValueError):
    """The scheduler cannot be reached, or not with the security asked for."""


@dataclass(frozen=True)
class TlsFiles:
    """PEM files of the client's TLS identity (the CLI's --tls-* flags)."""

    ca_file: Optional[str] = None
    cert: Optional[str] = None
    key: Optional[str] = None

    @property
    def given(self) -> bool:
        return any((self.ca_file, self.cert, self.key))


def security_for(address: str, files: TlsFiles) -> Any:
    """Return the ``distributed.Security`` to reach ``address`` with (None: plain TCP).

    ``tls://``: the files given, else Dask's configuration (``distributed.comm.tls.*``,
    e.g. DASK_DISTRIBUTED__COMM__TLS__CA_FILE); a CA and a client certificate are
    required. Certificates with a non-TLS address are refused: they would not be used.
    """
    from distributed.security import Security

    if not address.startswith('tls://'):
        if files.given:
            raise ClusterError(f'--tls-* files given but the scheduler address {address} is '
                               'not tls://')
        return None
    if files.given:
        security = Security(tls_ca_file=files.ca_file, tls_client_cert=files.cert,
                            tls_client_key=files.key, require_encryption=True)
    else:
        security = Security(require_encryption=True)   # from Dask's configuration
    if not (security.tls_ca_file and security.tls_client_cert):
        raise ClusterError(f'{address} needs a CA and a client certificate: give '
                           "--tls-ca-file, --tls-cert (and --tls-key) or set Dask's "
                           'distributed.comm.tls configuration')
    return security


def connect(address: str, security: Any = None, timeout: float = 10.0) -> Any:
    """Return a ``distributed.Client`` of the scheduler at ``address``.

    ClusterError when it cannot be reached in ``timeout`` seconds or refuses the
    handshake (a wrong certificate, a plain client on a TLS scheduler).
    """
    from distributed import Client

    try:
        return Client(address, security=security, timeout=timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as err:
        raise ClusterError(f'cannot reach the Dask scheduler at {address}: '
                           f'{type(err).__name__}: {err}') from None
