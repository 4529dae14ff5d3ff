"""The CLI shell: help, exit codes and the one-line error format."""
from __future__ import annotations

import subprocess
import sys

import pytest

from rpinn.cli.main import COMMANDS, cli, main


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rpinn.cli.main", *args], capture_output=True, text=True)


def test_help_lists_commands():
    r = run("--help")
    assert r.returncode == 0
    assert "systems" in r.stdout and "Usage: rpinn" in r.stdout


def test_systems_lists_bundled():
    r = run("systems")
    assert r.returncode == 0
    assert "friction " in r.stdout and "friction_linear" in r.stdout


def test_usage_error_is_exit_2():
    r = run("no-such-command")
    assert r.returncode == 2


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_available_command_has_help(name):
    from click.testing import CliRunner
    if name not in cli.list_commands(None):
        pytest.skip(f"{name} not implemented in this build")
    res = CliRunner().invoke(cli, [name, "--help"])
    assert res.exit_code == 0, res.output
    assert "Usage:" in res.output
    for param in cli.get_command(None, name).params:
        if getattr(param, "help", None) is None and param.param_type_name == "option":
            pytest.fail(f"option {param.name} of {name} has no help text")


def test_user_error_is_one_line_exit_1(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nstates: [a\n")
    # `systems` takes no SYSTEM; use the library error path through a command that loads a model
    code = ("import sys; from rpinn.cli.main import main; "
            "from rpinn.elimination.arr import ModelError\n"
            "import rpinn.cli.main as m, click\n"
            "@m.cli.command('boom')\n"
            "@click.argument('path')\n"
            "def boom(path):\n"
            "    from rpinn.elimination.model import load_model; load_model(path)\n"
            f"main(['boom', {str(bad)!r}] + sys.argv[1:])\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"error: {bad}: line ") and "YAML syntax error" in lines[0] and " — " in lines[0]
    assert "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-c", code, "--debug"], capture_output=True, text=True)
    assert r.returncode != 0 and "Traceback" in r.stderr
