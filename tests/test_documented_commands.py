"""Every shell command and Python block of README.md and docs/*.md runs as printed.

The fenced ``bash`` and ``python`` blocks are read from the files (a command per line, a
backslash joins lines), in the order a reader meets them: README.md, then the pages in
alphabetical order. Each runs in one copy of the repository (its tracked and new files; the
environment ``.venv`` shared), so that what it writes (runs/, reports/, README.md) stays out of
the checkout, and a later command finds what an earlier one made: a ``<stamp>`` in a path is the
newest directory there. A command passes when it exits 0, as it would in a terminal.

Commands that run closed loops, sweeps, benchmarks or test suites are marked slow (``make
test-all``); none is shortened, since no page says that one may be. Commands that need a
display, a browser left open, root and apt, a SLURM cluster or Chromium are skipped with the
reason. ``python -m pytest tests/test_documented_commands.py --collect-only -q`` lists them all.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest
from conftest import ROOT

# Set for every command this test runs: inside it (make test, make test-all) this test is left
# out instead of running itself again
INSIDE = "MGMPC_DOCUMENTED_COMMANDS"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
HOURS = 3600

if os.environ.get(INSIDE):
    pytest.skip("run by the documented-commands test itself", allow_module_level=True)


@dataclass(frozen=True)
class Block:
    """One command (or Python block) of a page, where it is printed."""

    page: str
    line: int
    kind: str  # "bash" or "python"
    text: str

    @property
    def id(self) -> str:
        words = re.sub(r"[^\w=./,-]+", " ", self.text.split("#")[0]).split()
        return f"{self.page}:{self.line}:" + "_".join(words)[:60]


def blocks(pages: list[Path] = PAGES, root: Path = ROOT) -> list[Block]:
    """Every command of the fenced ``bash``/``sh``/``console`` blocks and every ``python`` block
    of ``pages``, in reading order."""
    out = []
    for page in pages:
        text = page.read_text()
        name = str(page.relative_to(root))
        for m in re.finditer(r"^```(\w*)[^\n]*\n(.*?)^```", text, re.S | re.M):
            lang, body = m.group(1), m.group(2)
            first = text[: m.start()].count("\n") + 2
            if lang == "python":
                out.append(Block(name, first, "python", body))
            elif lang in ("bash", "sh", "console", "shell"):
                line = first
                assigned: set[str] = set()  # shell variables set by the block's earlier lines
                for command in re.split(r"(?<!\\)\n", body):
                    joined = re.sub(r"\s*\\\n\s*", " ", command).strip()
                    if joined and not joined.startswith("#"):
                        used = set(re.findall(r"\$\{?(\w+)", joined))
                        if used & assigned:  # one shell session: runs as one command
                            last = out.pop()
                            out.append(Block(name, last.line, "bash", f"{last.text}\n{joined}"))
                        else:
                            out.append(Block(name, line, "bash", joined))
                        assigned |= set(re.findall(r"(?:^|;\s*)(\w+)=", joined))
                    line += command.count("\n") + 1
    return out


# Why a command is not run here, by the first pattern that matches it.
SKIP = [
    (r"^make view(?!.*--web-viewer)", "opens the native Rerun viewer: needs a display"),
    (r"--web-viewer", "serves Rerun's web viewer until stopped: open it in a browser by hand"),
    (r"slurm-up|slurm-down|test-slurm|^sinfo|^export SLURM_CONF",
     "needs root and apt (scripts/slurm-local) or a SLURM cluster"),
    (r"submitit_slurm", "needs a SLURM cluster with partition cpu and account myproject"),
    (r"pip install", "installs packages from PyPI into the environment: run by hand"),
]  # fmt: skip
NEEDS_CHROMIUM = r"^make screenshot"
NEEDS_POSTGRES = r"\binitdb\b"  # a throwaway cluster, as the page says: as a non-root user
# Quick enough for the fast suite (seconds); every other command runs closed loops or suites.
FAST = [
    r"^make install\b",
    r"^make lint\b",
    r"^make docs\b",
    r"--cfg job",
    r"-m mgmpc\.report\.bench ",
]


def _marks(block: Block) -> list:
    for pattern, why in SKIP:
        if re.search(pattern, block.text):
            return [pytest.mark.skip(reason=why)]
    if re.search(NEEDS_CHROMIUM, block.text):
        return [
            pytest.mark.slow,
            pytest.mark.skipif(shutil.which("chromium") is None, reason="needs chromium"),
        ]
    if re.search(NEEDS_POSTGRES, block.text):
        return [
            pytest.mark.slow,
            pytest.mark.skipif(
                os.geteuid() == 0 or shutil.which("initdb") is None
                or importlib.util.find_spec("psycopg") is None,
                reason="needs PostgreSQL's initdb run as a non-root user, and psycopg",
            ),
        ]  # fmt: skip
    if block.kind == "bash" and any(re.search(p, block.text) for p in FAST):
        return []
    return [pytest.mark.slow]


BLOCKS = blocks()


@pytest.fixture(scope="module")
def copy(tmp_path_factory) -> Path:
    """The repository's tracked and new files in a tmp directory, ``.venv`` linked.

    The environment is brought up to date first, in the repository (``make install``, as a
    reader would have): run in the copy, an out-of-date install would install
    mgmpc editable from the copy into the shared ``.venv``.
    """
    subprocess.run(["make", "-C", str(ROOT), "--no-print-directory", "install"],
                   check=True, capture_output=True)  # fmt: skip
    where = tmp_path_factory.mktemp("checkout") / "mgmpc"
    listed = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard", "-z"],
        cwd=ROOT, capture_output=True, check=True,
    ).stdout.decode().split("\0")  # fmt: skip
    for rel in filter(None, listed):
        src = ROOT / rel
        if src.is_file():
            (where / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, where / rel)  # with its time: make sees .venv up to date
    os.symlink(ROOT / ".venv", where / ".venv")
    return where


def _stamps(command: str, where: Path) -> str | None:
    """``command`` with each ``<dir>/<stamp>`` the newest directory in ``<dir>`` of ``where``,
    or ``None`` when there is none yet."""

    def newest(m: re.Match) -> str:
        parent = where / m.group(1)
        dirs = sorted((p for p in parent.glob("*") if p.is_dir()), key=lambda p: p.stat().st_mtime)
        if not dirs:
            raise LookupError(m.group(1))
        return f"{m.group(1)}/{dirs[-1].name}"

    try:
        return re.sub(r"([\w./-]+)/<stamp>", newest, command)
    except LookupError:
        return None


@pytest.mark.parametrize(
    "block", [pytest.param(b, marks=_marks(b), id=b.id) for b in BLOCKS]
)  # fmt: skip
def test_a_documented_command_runs_as_printed(block: Block, copy: Path):
    env = {**os.environ, INSIDE: "1"}
    env.pop("MGMPC_PROGRESS", None)
    if block.kind == "python":
        proc = subprocess.run(
            [str(copy / ".venv" / "bin" / "python"), "-c", block.text],
            cwd=copy, env=env, capture_output=True, text=True, timeout=HOURS,
        )  # fmt: skip
    else:
        command = _stamps(block.text, copy)
        if command is None:
            pytest.skip(f"{block.text}: the directory it names is made by an earlier command")
        proc = subprocess.run(
            ["bash", "-c", command], cwd=copy, env=env, capture_output=True, text=True,
            timeout=24 * HOURS,
        )  # fmt: skip
    assert proc.returncode == 0, (
        f"{block.page}:{block.line}: {block.text}\n"
        f"exit {proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    )


def test_commands_are_read_as_a_reader_sees_them(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "Text `make inline` is no command.\n\n```bash\nmake a   # a comment\n# only a comment\n"
        "python -m x \\\n    --flag\n\nmake b\n```\n\n```yaml\nkey: 1\n```\n\n"
        "```python\nprint(1)\n```\n"
    )
    found = blocks([page], tmp_path)
    assert [(b.line, b.kind, b.text) for b in found] == [
        (4, "bash", "make a   # a comment"),
        (6, "bash", "python -m x --flag"),
        (9, "bash", "make b"),
        (17, "python", "print(1)\n"),
    ]


def test_lines_that_use_a_variable_an_earlier_line_set_run_as_one_session(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        '```bash\nmake a\nd=$(mktemp -d); touch "$d/x"\nls "$d" \\\n    -l\nmake b $e\n```\n'
    )
    found = blocks([page], tmp_path)
    assert [(b.line, b.text) for b in found] == [
        (2, "make a"),
        (3, 'd=$(mktemp -d); touch "$d/x"\nls "$d" -l'),
        (6, "make b $e"),
    ]


def test_every_page_is_read_and_every_skip_says_why():
    assert {b.page for b in BLOCKS} >= {"README.md", "docs/getting-started.md", "docs/rerun.md"}
    assert any(b.kind == "python" for b in BLOCKS)
    slurm = [b for b in BLOCKS if "submitit_slurm" in b.text and b.page == "docs/slurm.md"]
    assert slurm and "hydra.sweep.dir=/shared/runs/montecarlo/v1" in slurm[0].text  # joined
    assert all(m.kwargs.get("reason") for b in BLOCKS for m in _marks(b) if m.name == "skip")
