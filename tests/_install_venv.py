"""Test helper for the clean-venv install tests: one venv, the core wheel installed once.

Each install test needs a virtual environment holding rfseek's wheel and only what one install
line adds (``pip install 'rfseek[data]'``, ...). Building a fresh venv per test repeated the
venv, the core dependencies and numba's cold compile of rfseek's kernels (the cache follows
the installed files' path) in every test. ``StagedVenv`` builds the venv and installs the
core wheel once; ``StagedVenv.only`` adds a test's install lines and, when the test is done,
uninstalls every distribution they added and puts back any core distribution whose version
they changed, asserting that ``pip list`` is the core's again. Every test therefore sees
exactly the core set plus what its own install lines resolve to, as with its own fresh venv;
rfseek itself is never reinstalled, so its compiled kernels are reused.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import time
import venv
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

TIMEOUT_S = 900
PIP = ("-m", "pip", "--disable-pip-version-check")
INSTALL = (*PIP, "install", "--quiet", "--no-compile")
# The ``install_venv`` fixture: the shared venv with these install lines added, for one test.
InstallVenv = Callable[..., Path]


def clean_env() -> dict[str, str]:
    """This process's environment without ``PYTHONPATH`` and ``VIRTUAL_ENV``."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}


def children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(*argv: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run one command; print its wall and CPU time (``pytest -rP`` shows them)."""
    cpu_before_s, wall_before_s = children_cpu_s(), time.perf_counter()
    done = subprocess.run(
        [str(a) for a in argv], capture_output=True, text=True, cwd=cwd, env=clean_env(),
        timeout=TIMEOUT_S,
    )  # fmt: skip
    wall_s, cpu_s = time.perf_counter() - wall_before_s, children_cpu_s() - cpu_before_s
    shown = " ".join(Path(str(a)).name if os.sep in str(a) else str(a) for a in argv[:6])
    print(f"{wall_s:6.1f} s wall {cpu_s:6.1f} s CPU  {shown}")
    return done


def ok(done: subprocess.CompletedProcess[str]) -> str:
    """The command succeeded without a traceback; returns its stdout."""
    assert done.returncode == 0, (done.stdout + done.stderr)[-4000:]
    assert "Traceback" not in done.stderr, done.stderr[-4000:]
    return done.stdout


class StagedVenv:
    """A venv with the core wheel; ``only(...)`` lends it with some install lines added."""

    def __init__(self, where: Path, wheel: Path) -> None:
        wall_before_s = time.perf_counter()
        venv.EnvBuilder(with_pip=True).create(where)
        print(f"{time.perf_counter() - wall_before_s:6.1f} s wall  venv.EnvBuilder(with_pip=True)")
        self.where = where
        self.python = where / "bin" / "python"
        ok(run(self.python, *INSTALL, wheel, cwd=where))
        self.core = self._installed()
        assert "rfseek" in self.core, self.core

    def _installed(self) -> dict[str, str]:
        """Every distribution in the venv: normalised name -> version."""
        listed = json.loads(ok(run(self.python, *PIP, "list", "--format=json", cwd=self.where)))
        return {d["name"].lower().replace("_", "-"): d["version"] for d in listed}

    def restore(self) -> None:
        """Back to the core set: added distributions removed, changed versions put back."""
        now = self._installed()
        added = sorted(set(now) - set(self.core))
        if added:
            ok(run(self.python, *PIP, "uninstall", "--yes", "--quiet", *added, cwd=self.where))
        changed = [f"{n}=={v}" for n, v in self.core.items() if now.get(n) != v]
        if changed:
            ok(run(self.python, *INSTALL, "--no-deps", *changed, cwd=self.where))
        assert self._installed() == self.core, "the venv is not back to the core install"

    @contextmanager
    def only(self, *installs: tuple[str | Path, ...]) -> Iterator[Path]:
        """The venv holding the core wheel plus each of ``installs`` pip-installed in turn."""
        self.restore()
        try:
            for requirements in installs:
                ok(run(self.python, *INSTALL, *requirements, cwd=self.where))
            yield self.where
        finally:
            self.restore()
