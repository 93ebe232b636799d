"""A certificate directory is checked before any TLS handshake: each way it can be wrong gets
its own one-line error (a failed handshake looks, from zenoh, like a router that is not there)."""

import datetime
import os
import shutil

import pytest

from roboinfant.runtime import security


@pytest.fixture(scope="module")
def two_cas(tmp_path_factory):
    a, b = tmp_path_factory.mktemp("ca_a"), tmp_path_factory.mktemp("ca_b")
    security.make_certs(str(a), days=30)
    security.make_certs(str(b), days=30)
    return str(a), str(b)


def _copy(src, dst, replace=()):
    shutil.copytree(src, dst)
    for name, source in replace:
        shutil.copy(source, os.path.join(dst, name))
    return dst


def test_every_identity_of_a_fresh_directory_passes(two_cas):
    for ident in security.IDENTITIES:
        security.check_certs(two_cas[0], ident)


@pytest.mark.parametrize("case, message", [
    ("other_ca", "tracker.pem is not signed by its ca.pem"),
    ("other_identity", "tracker.pem is the certificate of motor, not of tracker"),
    ("other_key", "tracker-key.pem is not the key of tracker.pem"),
    ("junk_key", "tracker-key.pem is not a PEM private key"),
    ("junk_cert", "tracker.pem is not a PEM certificate"),
    ("no_key", "no tracker-key.pem"),
])
def test_each_wrong_directory_is_named(two_cas, tmp_path, case, message):
    a, b = two_cas
    d = str(tmp_path / "certs")
    if case == "other_ca":
        _copy(a, d, [("tracker.pem", f"{b}/tracker.pem"), ("tracker-key.pem",
                                                           f"{b}/tracker-key.pem")])
    elif case == "other_identity":
        _copy(a, d, [("tracker.pem", f"{a}/motor.pem"), ("tracker-key.pem",
                                                         f"{a}/motor-key.pem")])
    elif case == "other_key":
        _copy(a, d, [("tracker-key.pem", f"{a}/motor-key.pem")])
    else:
        _copy(a, d)
        target = {"junk_key": "tracker-key.pem", "junk_cert": "tracker.pem",
                  "no_key": "tracker-key.pem"}[case]
        if case == "no_key":
            os.unlink(os.path.join(d, target))
        else:
            with open(os.path.join(d, target), "w") as fh:
                fh.write("-----BEGIN CERTIFICATE-----\njunk\n-----END CERTIFICATE-----\n")
    with pytest.raises(ValueError, match=message) as exc:
        security.check_certs(d, "tracker")
    assert "\n" not in str(exc.value) and d in str(exc.value)
    security.check_certs(d, "motor" if case != "other_identity" else "learner")  # the rest is fine


def test_validity_is_checked(two_cas):
    now = datetime.datetime.now(datetime.UTC)
    with pytest.raises(ValueError, match="expired on"):
        security.check_certs(two_cas[0], "learner", now=now + datetime.timedelta(days=40))
    with pytest.raises(ValueError, match="valid only from"):
        security.check_certs(two_cas[0], "learner", now=now - datetime.timedelta(days=2))
