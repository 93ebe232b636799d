"""A secured bus: a certificate authority, one certificate per identity, mutual TLS on every link,
and zenoh access control at the router, deny by default.

Identities are the robot's services (each may put only its own streams and declare only its own
subscriptions, queryables and liveliness tokens), the router, and the tools, each with its own
rights: ``recorder`` (hears everything), ``observer`` (``echo``, ``hz``, ``topics``, ``nodes``:
hears, asks liveliness), ``launcher`` (hears every stream, for its monitor and live Foxglove
view, and asks a service to stop) and
``replay`` (stands in for the publishers it replays: puts data streams and their tokens).
"""

from __future__ import annotations

import datetime
import ipaddress
import os
from collections.abc import Iterable

from roboinfant.messages import topics

TOOL_IDENTITIES = ("recorder", "observer", "launcher", "replay")
IDENTITIES = ("router", *topics.SERVICES, *TOOL_IDENTITIES)  # and users' added services


def identities() -> tuple[str, ...]:
    """Every identity a certificate may name: the router, the services (a graph's added ones
    too) and the tools."""
    return ("router", *topics.services(), *TOOL_IDENTITIES)
ANY = "infant/*"  # every robot of the bus


def cert_paths(certs: str, identity: str) -> tuple[str, str]:
    """(certificate, private key) files of an identity in a certificate directory."""
    return os.path.join(certs, f"{identity}.pem"), os.path.join(certs, f"{identity}-key.pem")


def check_certs(certs: str, identity: str, now: datetime.datetime | None = None) -> None:
    """Raise ValueError naming what is wrong for ``identity`` in ``certs``: a missing or
    unreadable file, a certificate the CA did not sign, one of another identity, out of its
    validity, or a key that is not the certificate's. (A TLS handshake that fails on any of
    these looks, from zenoh, like a router that is not there.)"""
    if identity not in identities():
        raise ValueError(f"unknown identity {identity!r}; known: {', '.join(identities())}")
    ca_path = os.path.join(certs, "ca.pem")
    crt_path, key_path = cert_paths(certs, identity)
    for path in (ca_path, crt_path, key_path):
        if not os.path.isfile(path):
            raise ValueError(f"certificate directory {certs}: no {os.path.basename(path)} "
                             "(make one with `roboinfant certs DIR`)")
    from cryptography import x509
    from cryptography.exceptions import InvalidSignature
    from cryptography.hazmat.primitives import serialization
    from cryptography.x509.oid import NameOID

    def read(path: str, what: str, load):
        try:
            with open(path, "rb") as fh:
                return load(fh.read())
        except (OSError, ValueError, TypeError) as exc:
            raise ValueError(f"certificate directory {certs}: {os.path.basename(path)} is not "
                             f"a PEM {what} ({type(exc).__name__})") from None

    ca = read(ca_path, "certificate", x509.load_pem_x509_certificate)
    cert = read(crt_path, "certificate", x509.load_pem_x509_certificate)
    key = read(key_path, "private key",
               lambda data: serialization.load_pem_private_key(data, password=None))
    where = f"certificate directory {certs}: {os.path.basename(crt_path)}"
    try:
        cert.verify_directly_issued_by(ca)
    except (ValueError, TypeError, InvalidSignature):
        raise ValueError(f"{where} is not signed by its ca.pem (from another `roboinfant "
                         "certs` run?)") from None
    names = [a.value for a in cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)]
    if names != [identity]:
        owner = ", ".join(map(str, names)) or "no one"
        raise ValueError(f"{where} is the certificate of {owner}, not of {identity}")
    now = now or datetime.datetime.now(datetime.UTC)
    for c, name in ((ca, "ca.pem"), (cert, os.path.basename(crt_path))):
        if now < c.not_valid_before_utc:
            raise ValueError(f"certificate directory {certs}: {name} is valid only from "
                             f"{c.not_valid_before_utc:%Y-%m-%d %H:%M} UTC")
        if now > c.not_valid_after_utc:
            raise ValueError(f"certificate directory {certs}: {name} expired on "
                             f"{c.not_valid_after_utc:%Y-%m-%d %H:%M} UTC (make new ones with "
                             "`roboinfant certs DIR`)")
    pub = serialization.PublicFormat.SubjectPublicKeyInfo
    if (key.public_key().public_bytes(serialization.Encoding.PEM, pub)
            != cert.public_key().public_bytes(serialization.Encoding.PEM, pub)):
        raise ValueError(f"certificate directory {certs}: {os.path.basename(key_path)} is not "
                         f"the key of {os.path.basename(crt_path)}")


def make_certs(directory: str, hosts: Iterable[str] = (), days: int = 365) -> list[str]:
    """A CA and one certificate per identity (common name = identity) in ``directory``; the
    router's names ``hosts`` (addresses or DNS names) and the loopback. The files written."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

    os.makedirs(directory, exist_ok=True)
    now = datetime.datetime.now(datetime.UTC)
    start, end = now - datetime.timedelta(minutes=5), now + datetime.timedelta(days=days)

    def name(cn: str) -> x509.Name:
        return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn),
                          x509.NameAttribute(NameOID.ORGANIZATION_NAME, "roboinfant")])

    def write(path: str, data: bytes, secret: bool = False) -> None:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600 if secret else 0o644)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)

    def pem_key(key: ec.EllipticCurvePrivateKey) -> bytes:
        return key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                 serialization.NoEncryption())

    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca = (x509.CertificateBuilder().subject_name(name("roboinfant CA"))
          .issuer_name(name("roboinfant CA")).public_key(ca_key.public_key())
          .serial_number(x509.random_serial_number()).not_valid_before(start)
          .not_valid_after(end)
          .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
          .add_extension(x509.KeyUsage(digital_signature=True, key_cert_sign=True, crl_sign=True,
                                       content_commitment=False, key_encipherment=False,
                                       data_encipherment=False, key_agreement=False,
                                       encipher_only=False, decipher_only=False), critical=True)
          .sign(ca_key, hashes.SHA256()))
    written = [os.path.join(directory, "ca.pem"), os.path.join(directory, "ca-key.pem")]
    write(written[0], ca.public_bytes(serialization.Encoding.PEM))
    write(written[1], pem_key(ca_key), secret=True)
    alt: list[x509.GeneralName] = [x509.DNSName("localhost"),
                                   x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]
    for h in hosts:
        try:
            alt.append(x509.IPAddress(ipaddress.ip_address(h)))
        except ValueError:
            alt.append(x509.DNSName(h))
    for ident in identities():
        key = ec.generate_private_key(ec.SECP256R1())
        cert = (x509.CertificateBuilder().subject_name(name(ident)).issuer_name(ca.subject)
                .public_key(key.public_key()).serial_number(x509.random_serial_number())
                .not_valid_before(start).not_valid_after(end)
                .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
                .add_extension(x509.SubjectAlternativeName(alt if ident == "router" else
                                                           [x509.DNSName(ident)]),
                               critical=False)
                .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH,
                                                      ExtendedKeyUsageOID.CLIENT_AUTH]),
                               critical=False)
                .sign(ca_key, hashes.SHA256()))
        crt, kp = cert_paths(directory, ident)
        write(crt, cert.public_bytes(serialization.Encoding.PEM))
        write(kp, pem_key(key), secret=True)
        written += [crt, kp]
    return written


def tls_settings(certs: str, identity: str, listening: bool) -> dict:
    """zenoh's ``transport/link/tls`` for an identity: mutual TLS, the CA of ``certs``."""
    crt, key = cert_paths(certs, identity)
    out = {"root_ca_certificate": os.path.join(certs, "ca.pem"), "enable_mtls": True,
           "connect_certificate": crt, "connect_private_key": key}
    if listening:
        out.update(listen_certificate=crt, listen_private_key=key)
    return out


def _rule(rid: str, messages: list[str], keys: list[str]) -> dict:
    return {"id": rid, "messages": messages, "flows": ["ingress"], "permission": "allow",
            "key_exprs": sorted(set(keys))}


def _service_rules(svc: str) -> list[dict]:
    puts = [f"{ANY}/{s.name}" for s in topics.STREAMS if s.publisher == svc]
    subs = [f"{ANY}/{s.name}" for s in topics.STREAMS if svc in topics.readers(s.name)]
    answers = [f"{ANY}/control/stop/{svc}/**"] + [
        f"{ANY}/{q}" for q, owner in topics.QUERYABLES.items() if owner == svc]
    asks = [f"{ANY}/control/stop/{svc}/**"] + _asks(svc)
    rules = [_rule(f"{svc}-put", ["put"], puts),
             _rule(f"{svc}-answer", ["declare_queryable", "reply"], answers),
             _rule(f"{svc}-ask", ["query"], asks),
             _rule(f"{svc}-token", ["liveliness_token"], [f"{ANY}/alive/{svc}/**"])]
    if subs:
        rules.append(_rule(f"{svc}-hear", ["declare_subscriber"], subs))
    return rules


def _asks(who: str) -> list[str]:
    """The queryables ``who`` may ask (``topics.ASKERS``)."""
    return [f"{ANY}/{q}" for q, askers in topics.ASKERS.items() if who in askers]


def _tool_rules(tool: str) -> list[dict]:
    every = [f"{ANY}/**"]
    if tool == "recorder":  # a node like the services: health, token, stop queryable
        own = [f"{ANY}/{q}" for q, owner in topics.QUERYABLES.items() if owner == "recorder"]
        return [_rule("recorder-hear", ["declare_subscriber"], every),
                _rule("recorder-put", ["put"], [f"{ANY}/{s.name}" for s in topics.STREAMS
                                                if s.publisher == "recorder"]),
                _rule("recorder-token", ["liveliness_token"], [f"{ANY}/alive/recorder/**"]),
                _rule("recorder-answer", ["declare_queryable", "reply"],
                      [f"{ANY}/control/stop/recorder/**", *own])]
    if tool == "observer":  # hears; asks only what ASKERS lets it (a recording's pause)
        return [_rule("observer-hear", ["declare_subscriber"], every),
                _rule("observer-ask", ["query"], _asks("observer"))]
    if tool == "launcher":  # its monitor and live Foxglove view hear every stream
        return [_rule("launcher-hear", ["declare_subscriber"], every),
                _rule("launcher-ask", ["query"], [f"{ANY}/control/stop/**",
                                                  *_asks("launcher")])]
    if tool == "replay":  # and it answers the operator's steering (replay/*)
        data = [f"{ANY}/{s.name}" for s in topics.STREAMS if s.kind == "data"]
        own = [f"{ANY}/{q}" for q, owner in topics.QUERYABLES.items() if owner == "replay"]
        return [_rule("replay-put", ["put"], data),
                _rule("replay-token", ["liveliness_token"], [f"{ANY}/alive/**"]),
                _rule("replay-answer", ["declare_queryable", "reply"], own)]
    raise ValueError(f"no rights defined for {tool!r}")


def access_control() -> dict:
    """zenoh's ``access_control`` for the router: deny by default; each identity (certificate
    common name) may put, declare and ask only what its part needs; every certified identity
    hears liveliness, and the router delivers to each what it was allowed to subscribe."""
    rules = [{"id": "deliver", "messages": ["put", "delete", "query", "reply",
                                            "declare_subscriber", "declare_queryable",
                                            "liveliness_token", "liveliness_query",
                                            "declare_liveliness_subscriber"],
              "flows": ["egress"], "permission": "allow", "key_exprs": ["**"]},
             _rule("liveliness", ["liveliness_query", "declare_liveliness_subscriber"],
                   [f"{ANY}/alive/**"])]
    subjects, policies = [], []
    for ident in (*topics.services(), *TOOL_IDENTITIES):
        own = _service_rules(ident) if ident in topics.services() else _tool_rules(ident)
        rules += own
        subjects.append({"id": ident, "cert_common_names": [ident]})
        policies.append({"id": f"{ident}-policy", "subjects": [ident],
                         "rules": ["deliver", "liveliness", *(r["id"] for r in own)]})
    return {"enabled": True, "default_permission": "deny", "rules": rules,
            "subjects": subjects, "policies": policies}
