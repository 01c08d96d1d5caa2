"""ZenohGroundLink over mTLS: a GCS with a certificate from the CA gets replies; one without is refused."""

from __future__ import annotations

import asyncio
import datetime
import ipaddress
import json

import pytest
from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import NameOID

from onboard.adapters.ground import GroundRequest
from onboard.adapters.zenoh_link import ZenohGroundLink
from onboard.config import TlsConfig, ZenohConfig


def _name(cn: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn)])


def _write(path, key, cert) -> None:
    path.with_suffix(".key").write_bytes(key.private_bytes(serialization.Encoding.PEM,
                                                           serialization.PrivateFormat.PKCS8,
                                                           serialization.NoEncryption()))
    path.with_suffix(".pem").write_bytes(cert.public_bytes(serialization.Encoding.PEM))


def make_pki(tmp):
    now = datetime.datetime.now(datetime.timezone.utc)
    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca = (x509.CertificateBuilder().subject_name(_name("stratos-test-ca")).issuer_name(_name("stratos-test-ca"))
          .public_key(ca_key.public_key()).serial_number(x509.random_serial_number())
          .not_valid_before(now - datetime.timedelta(minutes=5)).not_valid_after(now + datetime.timedelta(days=1))
          .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
          .sign(ca_key, hashes.SHA256()))
    _write(tmp / "ca", ca_key, ca)

    def leaf(name: str, server: bool) -> None:
        k = ec.generate_private_key(ec.SECP256R1())
        b = (x509.CertificateBuilder().subject_name(_name(name)).issuer_name(ca.subject).public_key(k.public_key())
             .serial_number(x509.random_serial_number()).not_valid_before(now - datetime.timedelta(minutes=5))
             .not_valid_after(now + datetime.timedelta(days=1)))
        if server:
            b = b.add_extension(x509.SubjectAlternativeName([x509.DNSName("localhost"),
                                                             x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]),
                                critical=False)
        _write(tmp / name, k, b.sign(ca_key, hashes.SHA256()))
    leaf("uav", True)
    leaf("gcs", False)


@pytest.mark.timeout(60)
async def test_mtls(tmp_path, tcp_port) -> None:
    from gcs.adapters.uplink import UplinkConfig, UplinkError, ZenohUplink
    from shared.plan import Command, Signer, generate_private_key
    make_pki(tmp_path)
    tls = TlsConfig(tmp_path / "ca.pem", tmp_path / "uav.pem", tmp_path / "uav.key", mtls=True)
    link = ZenohGroundLink("ts1", ZenohConfig(listen=(f"tls/127.0.0.1:{tcp_port}",), lease_ms=500, tls=tls))
    await link.open()

    async def serve() -> None:
        while True:
            item = await link.recv()
            if isinstance(item, GroundRequest):
                item.respond(json.dumps({"accepted": True, "reason": "tls ok", "detail": {}}).encode())

    server = asyncio.ensure_future(serve())
    signer = Signer(generate_private_key(), "ts1")
    ep = (f"tls/127.0.0.1:{tcp_port}",)
    try:
        good = await asyncio.to_thread(ZenohUplink, UplinkConfig(
            "ts1", ep, timeout_s=3, root_ca_certificate=str(tmp_path / "ca.pem"),
            connect_certificate=str(tmp_path / "gcs.pem"), connect_private_key=str(tmp_path / "gcs.key")), signer)
        try:
            assert await asyncio.to_thread(good.wait_connected, 5)
            r = await asyncio.to_thread(good.send_command, Command("hold"))
            assert r.accepted and r.reason == "tls ok"
        finally:
            await asyncio.to_thread(good.close)
        bad = await asyncio.to_thread(ZenohUplink, UplinkConfig(
            "ts1", ep, timeout_s=1, root_ca_certificate=str(tmp_path / "ca.pem")), signer)
        try:
            assert not await asyncio.to_thread(bad.wait_connected, 2)      # no client certificate: refused
            with pytest.raises(UplinkError):
                await asyncio.to_thread(bad.send_command, Command("hold"))
        finally:
            await asyncio.to_thread(bad.close)
    finally:
        server.cancel()
        await link.close()
