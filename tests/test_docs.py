"""The documentation's code blocks run: every ```python block and every ``$ rpinn ...`` line of a
```console block of README.md and docs/*.md.

The blocks of one file run in order, in one namespace and one temporary working folder (a later
block may use what an earlier one wrote, as a reader following the page would), with the bundled
systems. A block whose last non-blank line before the fence is ``<!-- doc-test: skip (why) -->`` is
not run (the reason is required: a full fit takes minutes); in a console block only the ``$ rpinn``
commands are run (their printed output is not compared: figures change with the defaults; the exit
status must be 0). Each file's test prints how many blocks and commands it ran and skipped.
"""
from __future__ import annotations

import contextlib
import importlib
import io
import re
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(?P<lang>[\w-]*)[ \t]*\n(?P<body>.*?)^```[ \t]*$", re.S | re.M)
SKIP = re.compile(r"^<!--\s*doc-test:\s*skip\s*\((?P<why>[^)]+)\)\s*-->$")
LANGS = ("python", "console")


@dataclass
class Block:
    path: str
    line: int           # line of the opening fence
    lang: str
    body: str
    skip: str | None    # the marker's reason, None when the block runs

    @property
    def where(self) -> str:
        return f"{self.path}:{self.line}"


class DocBlockFailed(AssertionError):
    pass


def blocks_of(text: str, path: str = "<doc>") -> list[Block]:
    """The python and console blocks of a markdown text, with their skip markers."""
    out = []
    for m in FENCE.finditer(text):
        if m["lang"] not in LANGS:
            continue
        before = [ln.strip() for ln in text[:m.start()].splitlines() if ln.strip()]
        marker = SKIP.match(before[-1]) if before else None
        if before and before[-1].startswith("<!-- doc-test") and marker is None:
            raise DocBlockFailed(f"{path}:{text[:m.start()].count(chr(10)) + 1}: malformed marker {before[-1]!r}; "
                                 "write <!-- doc-test: skip (reason) -->")
        out.append(Block(path, text[:m.start()].count("\n") + 1, m["lang"], m["body"],
                         marker["why"].strip() if marker else None))
    return out


def run_cli_line(command: str) -> tuple[int, str, str]:
    """``rpinn ARGS`` in-process: (exit status, stdout, stderr)."""
    from rpinn.cli.main import main
    argv = shlex.split(command, comments=True)
    assert argv[0] == "rpinn"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main(argv[1:])
            code = 0
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return code, out.getvalue(), err.getvalue()


def run_blocks(blocks: list[Block]) -> dict[str, int]:
    """Run the blocks in order in the current folder; counts of what ran and what was skipped."""
    counts = {"python": 0, "commands": 0, "skipped": 0, "not rpinn": 0}
    namespace: dict = {"__name__": "__doc_example__"}
    before = set(sys.modules)
    here = str(Path.cwd())
    sys.path.insert(0, here)                                  # a module an earlier block wrote (rpinn export)
    try:
        for b in blocks:
            if b.skip is not None:
                counts["skipped"] += 1
                continue
            if b.lang == "python":
                importlib.invalidate_caches()                 # see files the commands before it wrote
                try:
                    exec(compile(b.body, b.where, "exec"), namespace)
                except Exception as exc:   # any failure of an example is the test's failure
                    raise DocBlockFailed(f"{b.where}: the python block raised {type(exc).__name__}: {exc}") from exc
                counts["python"] += 1
                continue
            for ln in b.body.splitlines():
                if not ln.startswith("$ "):
                    continue
                command = ln[2:].strip()
                if not command.startswith("rpinn "):
                    counts["not rpinn"] += 1
                    continue
                code, out, err = run_cli_line(command)
                if code != 0:
                    raise DocBlockFailed(f"{b.where}: `{command}` exited {code}: {(err or out).strip()[-500:]}")
                counts["commands"] += 1
    finally:
        sys.path.remove(here)
        for name in set(sys.modules) - before:                # modules the examples wrote and imported
            module = sys.modules.get(name)
            if module is not None and str(getattr(module, "__file__", "") or "").startswith(here):
                del sys.modules[name]
    return counts


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_code_blocks_run(doc, tmp_path, monkeypatch, capsys):
    blocks = blocks_of(doc.read_text(), str(doc.relative_to(ROOT)))
    if not blocks:
        pytest.skip("no python or console block")
    monkeypatch.chdir(tmp_path)
    counts = run_blocks(blocks)
    with capsys.disabled():
        print(f"\n  {doc.relative_to(ROOT)}: ran {counts['python']} python block(s) and {counts['commands']} "
              f"rpinn command(s); skipped {counts['skipped']} marked block(s), {counts['not rpinn']} other "
              f"command(s)", end="")
    assert counts["python"] + counts["commands"] + counts["skipped"] > 0


# -- the runner itself can fail -------------------------------------------------------------------
PAGE = """\
Some prose.

```python
x = 1 + 1
```

<!-- doc-test: skip (takes an hour) -->
```python
raise RuntimeError("never run")
```

```console
$ rpinn systems
friction ...
```
"""


def test_the_runner_runs_skips_and_counts(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = blocks_of(PAGE)
    assert [(b.lang, b.skip) for b in blocks] == [("python", None), ("python", "takes an hour"), ("console", None)]
    assert run_blocks(blocks) == {"python": 1, "commands": 1, "skipped": 1, "not rpinn": 0}


@pytest.mark.parametrize("page, message", [
    ("```python\nfrom rpinn.systems import load\nload('no_such_model')\n```\n", "<doc>:1: the python block raised"),
    ("```console\n$ rpinn simulate friction --fault f9=1\n```\n", "exited 1: error: "),
    ("<!-- doc-test: skip -->\n```python\n1\n```\n", "malformed marker"),
])
def test_a_failing_block_fails(page, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(DocBlockFailed, match=re.escape(message)):
        run_blocks(blocks_of(page))
