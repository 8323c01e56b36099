"""The link key file (ground/protocol/link_key.py), `wnc keys` and the header generator's --key."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ground.cli.main import app
from ground.protocol.link_key import KEY_ENV, KeyFileError, default_key_path, load_key, write_key
from ground.protocol.node_config import load_node_config, render_header

runner = CliRunner()


def test_written_key_reads_back_with_mode_0600(tmp_path: Path) -> None:
    old = os.umask(0)  # the file must be 0600 whatever the umask
    try:
        key = write_key(tmp_path / "sub" / "link.key")
    finally:
        os.umask(old)
    path = tmp_path / "sub" / "link.key"
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700
    assert len(key) == 32 and load_key(path) == key
    assert write_key(tmp_path / "other.key") != key  # fresh randomness each time


def test_existing_key_is_kept_unless_forced(tmp_path: Path) -> None:
    path = tmp_path / "link.key"
    first = write_key(path)
    with pytest.raises(KeyFileError, match="exists; pass --force"):
        write_key(path)
    assert load_key(path) == first
    second = write_key(path, force=True)
    assert load_key(path) == second != first


@pytest.mark.parametrize(
    ("text", "mode", "message"),
    [
        (None, 0o600, "not found: create it with `wnc keys new"),
        ('format = "wnc-link-key"\nversion = 1\nkey = "' + "ab" * 32 + '"\n', 0o644,
         "mode 0644, open to other users: run `chmod 600"),
        ("key = [unclosed\n", 0o600, "unreadable: not a TOML key file"),
        ('format = "other"\nversion = 1\nkey = "' + "ab" * 32 + '"\n', 0o600,
         "is not a wnc-link-key version 1 file"),
        ('format = "wnc-link-key"\nversion = 2\nkey = "' + "ab" * 32 + '"\n', 0o600,
         "is not a wnc-link-key version 1 file"),
        ('format = "wnc-link-key"\nversion = 1\nkey = "' + "ab" * 31 + '"\n', 0o600,
         "key must be 64 hexadecimal digits"),
        ('format = "wnc-link-key"\nversion = 1\nkey = "' + "zz" * 32 + '"\n', 0o600,
         "key must be 64 hexadecimal digits"),
        ('format = "wnc-link-key"\nversion = 1\nkey = "' + "ab " * 21 + 'a"\n', 0o600,
         "key must be 64 hexadecimal digits"),
        ('format = "wnc-link-key"\nversion = 1\nkey = 5\n', 0o600,
         "key must be 64 hexadecimal digits"),
        (b"\xff\xfe not text", 0o600, "unreadable: not a TOML key file"),
    ],
)  # fmt: skip
def test_bad_key_files_are_refused_with_one_sentence(
    tmp_path: Path, text: str | bytes | None, mode: int, message: str
) -> None:
    path = tmp_path / "link.key"
    if text is not None:
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        path.chmod(mode)
    with pytest.raises(KeyFileError) as exc:
        load_key(path)
    msg = str(exc.value)
    assert message in msg and str(path) in msg
    assert "\n" not in msg


def test_env_names_the_default_key_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(KEY_ENV, str(tmp_path / "k.key"))
    assert default_key_path() == tmp_path / "k.key"
    key = write_key(default_key_path())
    assert load_key() == key


def test_cli_keys_new_and_check(tmp_path: Path) -> None:
    path = tmp_path / "link.key"
    res = runner.invoke(app, ["keys", "new", str(path)])
    assert res.exit_code == 0, res.output
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert runner.invoke(app, ["keys", "check", str(path)]).exit_code == 0
    again = runner.invoke(app, ["keys", "new", str(path)])
    assert again.exit_code == 2
    assert again.output.startswith("error: ") and again.output.count("\n") == 1
    assert runner.invoke(app, ["keys", "new", str(path), "--force"]).exit_code == 0
    path.chmod(0o640)
    bad = runner.invoke(app, ["keys", "check", str(path)])
    assert bad.exit_code == 1 and bad.output.startswith("error: ") and "chmod 600" in bad.output


def test_header_carries_the_key_only_when_given(tmp_path: Path) -> None:
    cfg = load_node_config("quadrotor")
    key = bytes(range(32))
    text = render_header(cfg, "x", key)
    line = next(ln for ln in text.splitlines() if ln.startswith("#define WNC_APP_SIGN_KEY"))
    values = [int(v.strip().rstrip("u"), 16) for v in line.split("{")[1].split("}")[0].split(",")]
    assert bytes(values) == key
    assert "WNC_APP_SIGN_KEY" not in render_header(cfg, "x")
    with pytest.raises(ValueError, match="32 bytes"):
        render_header(cfg, "x", b"short")


def test_header_generator_refuses_a_bad_key_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.key"
    bad.write_text("garbage = \n")
    bad.chmod(0o600)
    out = tmp_path / "wnc_app_config.h"
    proc = subprocess.run(
        [sys.executable, "-m", "ground.protocol.node_config", "header",
         "firmware/config/quadrotor.toml", str(out), "--key", str(bad)],
        capture_output=True, text=True, cwd=Path(__file__).resolve().parents[2],
    )  # fmt: skip
    assert proc.returncode != 0 and not out.exists()
    assert proc.stderr.strip().startswith("error: key file") and "Traceback" not in proc.stderr
    good = tmp_path / "good.key"
    write_key(good)
    proc = subprocess.run(
        [sys.executable, "-m", "ground.protocol.node_config", "header",
         "firmware/config/quadrotor.toml", str(out), "--key", str(good)],
        capture_output=True, text=True, cwd=Path(__file__).resolve().parents[2],
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert stat.S_IMODE(out.stat().st_mode) == 0o600  # the header holds the secret
    assert "WNC_APP_SIGN_KEY" in out.read_text()
