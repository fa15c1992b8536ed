"""Every code block in README.md and docs/*.md runs as written.

Each Markdown file is one test, run in a fresh interpreter in a fresh temporary folder (so
nothing a block registers or changes leaks into other tests): its ``python`` blocks in order
in one namespace (a later block may use what an earlier one defined or wrote), and the
``vqtam ...`` lines of its ``bash`` blocks through the CLI's ``main``, in order with the
Python blocks, each expected to exit 0. Lines that set up an environment or start a long job
(``./run ...``, ``pip ...``, ``PYTHONPATH=src python ...``) are not run here: the README's
two commands are CI itself, and the examples have tests of their own. A block preceded by
``<!-- not run: REASON -->`` is skipped, with its reason, and counted.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

#: Shell lines that are documented but not run by this test, and why.
NOT_RUN_PREFIXES = {
    "./run": "bootstraps an environment; the README's commands are what CI runs",
    "pip ": "installs packages; checked by the install tests",
    "PYTHONPATH=src python": "a script or test run with its own tests",
    "python ": "a script run with its own tests",
    "d=$(mktemp": "a fresh-clone recipe",
    "git ": "a fresh-clone recipe",
    "cd ": "a fresh-clone recipe",
}

FENCE = re.compile(r"^```(\w*)\s*$")
#: A comment that states what the block prints: ``# -> completed 0.15 deg`` on its own line
#: after the statement, or after it on the same line.
EXPECT = re.compile(r"#\s*->\s*(.+?)\s*$")
NOT_RUN = re.compile(r"<!--\s*not run:\s*(.+?)\s*-->")


def blocks(path: Path) -> list[tuple[str, str, int, str | None]]:
    """The fenced blocks of ``path``: (language, code, first line number, not-run reason)."""
    out, lines = [], path.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if not match:
            i += 1
            continue
        language, start = match.group(1), i + 1
        reason = None
        for back in range(i - 1, max(i - 3, -1), -1):
            skip = NOT_RUN.search(lines[back])
            if skip:
                reason = skip.group(1)
                break
            if lines[back].strip():
                break
        j = start
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        out.append((language, "\n".join(lines[start:j]), start + 1, reason))
        i = j + 1
    return out


def shell_commands(code: str) -> list[str]:
    """The commands of a bash block, continuation lines joined, comments dropped."""
    joined = code.replace("\\\n", " ")
    commands = []
    for line in joined.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        commands.append(line)
    return commands


def expectations(code: str) -> list[str]:
    """The ``# -> text`` comments of a python block, in order: lines it must print."""
    return [m.group(1) for line in code.splitlines() if (m := EXPECT.search(line))]


def printed_matches(expected: str, printed: str) -> bool:
    """Whether a printed line says what the comment says, numbers to the comment's digits.

    Text between numbers must be equal (whitespace collapsed); each number of the comment
    must equal the printed number rounded to as many decimals as the comment shows.
    """
    import re as _re

    num = _re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
    e_nums, p_nums = num.findall(expected), num.findall(printed)
    e_text = " ".join(num.sub("#", expected).split())
    p_text = " ".join(num.sub("#", printed).split())
    if e_text != p_text or len(e_nums) != len(p_nums):
        return False
    for e, p in zip(e_nums, p_nums, strict=True):
        decimals = len(e.split(".")[1]) if "." in e and "e" not in e.lower() else 0
        if "e" in e.lower():
            if abs(float(e) - float(p)) > 1e-12 + 1e-3 * abs(float(e)):
                return False
        elif abs(round(float(p), decimals) - float(e)) > 0.5 * 10.0**-decimals + 1e-12:
            return False
    return True


#: Runs a plan of steps in a fresh interpreter: ("python", code, where) blocks in one
#: namespace, ("cli", command, where) lines through vqtam.cli.main; stops at the first
#: failure and says where, on its last line, with exit status 1.
RUNNER = r"""
import contextlib, io, json, shlex, sys, traceback, warnings
from vqtam.sizing import MapSizeWarning
plan = json.load(open(sys.argv[1], encoding="utf-8"))
namespace = {"__name__": "__docs__"}
MATCHER
for kind, code, where, *expect in plan:
    if kind == "python":
        out = io.StringIO()
        try:
            # a python block that shows a too-small map says so, or it is an error here
            with contextlib.redirect_stdout(out), warnings.catch_warnings():
                warnings.simplefilter("error", MapSizeWarning)
                exec(compile(code, where, "exec"), namespace)
        except BaseException as error:
            sys.stdout.write(out.getvalue())
            traceback.print_exc()
            print(f"FAILED: the python block at {where}: {error!r}")
            sys.exit(1)
        sys.stdout.write(out.getvalue())
        lines, at = out.getvalue().splitlines(), 0
        for want in (expect[0] if expect else []):
            while at < len(lines) and not printed_matches(want, lines[at]):
                at += 1
            if at == len(lines):
                print(f"FAILED: the python block at {where} does not print `{want}` "
                      f"(its comment # -> {want}); it printed {out.getvalue().splitlines()}")
                sys.exit(1)
            at += 1
    else:
        from vqtam.cli import main
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            try:
                status = main(shlex.split(code, comments=True)[1:])
            except SystemExit as stop:
                status = stop.code
        if status not in (0, None):
            print(f"FAILED: `{code}` at {where} exited {status}: {err.getvalue().strip()}")
            sys.exit(1)
print("OK", len(plan))
"""


def _runner() -> str:
    """RUNNER with the matcher's source in it (the subprocess imports nothing of this file)."""
    import inspect

    return RUNNER.replace("MATCHER", inspect.getsource(printed_matches))


def plan_of(path: Path) -> list[tuple[str, str, str]]:
    """The steps this test runs for ``path``, in the file's order."""
    plan = []
    for language, code, line, reason in blocks(path):
        where = f"{path.name}:{line}"
        if reason is not None:
            continue
        if language == "python":
            plan.append(("python", code, where, expectations(code)))
        elif language in ("bash", "sh", "console"):
            for command in shell_commands(code):
                if command.startswith("vqtam "):
                    plan.append(("cli", command, where))
                elif not any(command.startswith(p) for p in NOT_RUN_PREFIXES):
                    raise AssertionError(
                        f"{where}: `{command}` is neither a vqtam command nor a documented "
                        f"exception ({', '.join(NOT_RUN_PREFIXES)}); mark the block "
                        "<!-- not run: REASON --> if it must not run"
                    )
    return plan


def run_plan(plan, folder: Path) -> subprocess.CompletedProcess:
    """Run ``plan`` in a fresh interpreter with ``folder`` as its working directory."""
    plan_file = folder / ".docs-plan.json"
    plan_file.write_text(json.dumps(plan), encoding="utf-8")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-c", _runner(), str(plan_file)],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )


@pytest.mark.slow
@pytest.mark.parametrize("path", DOCS, ids=[p.name for p in DOCS])
def test_every_code_block_runs_as_written(path, tmp_path):
    plan = plan_of(path)
    assert len(plan) == runnable(path)
    if not plan:
        return
    done = run_plan(plan, tmp_path)
    last = (done.stdout.strip().splitlines() or [""])[-1]
    assert done.returncode == 0, f"{last}\n{done.stderr[-3000:]}"
    assert last == f"OK {len(plan)}"


def runnable(path: Path) -> int:
    """How many python blocks and vqtam lines of ``path`` this test runs."""
    count = 0
    for language, code, _, reason in blocks(path):
        if reason is not None:
            continue
        if language == "python":
            count += 1
        elif language in ("bash", "sh", "console"):
            count += sum(c.startswith("vqtam ") for c in shell_commands(code))
    return count


def test_the_docs_show_runnable_code_and_say_why_any_block_is_not_run():
    total = sum(runnable(p) for p in DOCS)
    assert total >= 15, f"only {total} runnable code blocks and CLI lines in the docs"
    for path in DOCS:
        for _, _, line, reason in blocks(path):
            assert reason is None or len(reason) >= 8, f"{path.name}:{line}: say why it is not run"


def test_the_block_parser_finds_fences_reasons_and_continuations(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text(
        "text\n```python\na = 1\n```\n<!-- not run: needs a robot -->\n```bash\n"
        "vqtam fit a.csv \\\n  --memory 2\n# comment\n./run test\n```\n",
        encoding="utf-8",
    )
    found = blocks(doc)
    assert [(lang, reason) for lang, _, _, reason in found] == [
        ("python", None),
        ("bash", "needs a robot"),
    ]
    assert shell_commands(found[1][1]) == ["vqtam fit a.csv    --memory 2", "./run test"]


def test_a_failing_block_or_cli_line_is_reported_with_where_and_why(tmp_path):
    done = run_plan(
        [("python", "x = 1", "a.md:1"), ("cli", "vqtam fit missing.csv", "a.md:3")], tmp_path
    )
    assert done.returncode == 1 and "`vqtam fit missing.csv` at a.md:3 exited 2" in done.stdout
    assert "missing.csv" in done.stdout
    done = run_plan([("python", "import numpy\nundefined_name", "b.md:7")], tmp_path)
    assert done.returncode == 1 and "the python block at b.md:7" in done.stdout
    assert "NameError" in done.stdout
    done = run_plan(
        [("python", "y = 2", "c.md:1"), ("python", "assert y == 2", "c.md:5")], tmp_path
    )
    assert done.returncode == 0 and done.stdout.strip().endswith("OK 2")  # one namespace


def test_a_printed_value_comment_is_checked_to_its_digits():
    assert printed_matches("completed 0.152 -0.001 True", "completed 0.15234 -0.0012 True")
    assert not printed_matches("completed 0.50 deg, -0.003 s, True", "completed 0.152 -0.001 True")
    assert not printed_matches("completed 0.50 -0.003 True", "completed 0.152 -0.001 True")
    assert printed_matches("6 (300, 6)", "6   (300, 6)")
    assert not printed_matches("6 (300, 6)", "7 (300, 6)")
    assert not printed_matches("completed 0.41 deg", "stopped 0.41 deg")
    assert expectations("x = 1\nprint(x)  # -> 1\n# -> 2\n# plain comment 3") == ["1", "2"]


def test_a_block_that_does_not_print_what_its_comment_says_fails(tmp_path):
    ok = [("python", "print('a', 0.1234)\nprint('b')", "d.md:1", ["a 0.12", "b"])]
    done = run_plan(ok, tmp_path)
    assert done.returncode == 0, done.stdout
    bad = [("python", "print('a', 0.1234)", "d.md:1", ["a 0.13"])]
    done = run_plan(bad, tmp_path)
    assert done.returncode == 1 and "does not print `a 0.13`" in done.stdout


def test_every_value_comment_in_the_docs_is_a_printed_line_comment():
    """``# ->`` comments sit in python blocks that print (so the slow test checks them)."""
    n = 0
    for path in DOCS:
        for language, code, line, reason in blocks(path):
            found = expectations(code)
            n += len(found)
            if found:
                assert language == "python" and reason is None, f"{path.name}:{line}"
                assert "print(" in code, f"{path.name}:{line}: nothing printed"
    assert n >= 2
