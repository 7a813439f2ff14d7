"""The AUTO-07p harness shared by the benchmarks that run it (bench_small.py, bench_auto.py,
auto_reference_pd.py): the Fortran source of an equations file (FUNC and STPNT around a
body, the empty routines AUTO links against, the Roessler system's body), linking it with
the -O2 build of benchmarks/setup_auto.sh, running the executable on a constants file and
reading its fort.7.
"""

from __future__ import annotations

import math
import resource
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

__all__ = ["STUBS", "FUNC_HEAD", "equations_file", "ROESSLER_FUNC", "roessler_start",
           "O2_BUILD", "have_o2_build", "build_executable", "AutoRun", "run_auto",
           "parse_fort7", "write_constants"]

ROOT = Path(__file__).resolve().parents[1]
#: AUTO-07p built at -O2 by benchmarks/setup_auto.sh (library and main program).
O2_BUILD = ROOT / ".venv-auto" / "auto-O2"

#: The routines AUTO-07p calls that these problems do not use.
STUBS = """
      SUBROUTINE BCND
      END SUBROUTINE BCND

      SUBROUTINE ICND
      END SUBROUTINE ICND

      SUBROUTINE FOPT
      END SUBROUTINE FOPT

      SUBROUTINE PVLS
      END SUBROUTINE PVLS
"""

#: FUNC's declarations (AUTO's interface: f, df/du and df/dpar on request by IJAC).
FUNC_HEAD = """      SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
      IMPLICIT NONE
      INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
      DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
      DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
      DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)"""


def equations_file(func_body: str, start_body: str, *, func_locals: str = "",
                   start_locals: str = "", comment: str = "") -> str:
    """An AUTO-07p equations file: FUNC with ``func_body`` (local declarations
    ``func_locals``), STPNT with ``start_body`` (``start_locals``), the empty routines.
    Every body line is given with its Fortran indentation; ``comment`` lines (each starting
    with '!') go first."""
    head = f"{comment.rstrip()}\n" if comment else ""
    fl = f"\n{func_locals.rstrip()}" if func_locals else ""
    sl = f"\n{start_locals.rstrip()}" if start_locals else ""
    return f"""{head}{FUNC_HEAD}{fl}
{func_body.rstrip()}
      END SUBROUTINE FUNC

      SUBROUTINE STPNT(NDIM,U,PAR,T)
      IMPLICIT NONE
      INTEGER, INTENT(IN) :: NDIM
      DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM),PAR(*)
      DOUBLE PRECISION, INTENT(IN) :: T{sl}
{start_body.rstrip()}
      END SUBROUTINE STPNT
{STUBS}"""


#: Roessler's f, df/du and df/dpar with PAR(1) = a, PAR(2) = b, PAR(3) = c.
ROESSLER_FUNC = """      F(1) = -U(2) - U(3)
      F(2) = U(1) + PAR(1)*U(2)
      F(3) = PAR(2) + U(3)*(U(1) - PAR(3))
      IF (IJAC == 0) RETURN
      DFDU(1,1) = 0.0d0
      DFDU(1,2) = -1.0d0
      DFDU(1,3) = -1.0d0
      DFDU(2,1) = 1.0d0
      DFDU(2,2) = PAR(1)
      DFDU(2,3) = 0.0d0
      DFDU(3,1) = U(3)
      DFDU(3,2) = 0.0d0
      DFDU(3,3) = U(1) - PAR(3)
      IF (IJAC == 1) RETURN
      DFDP(1:3,1:3) = 0.0d0
      DFDP(2,1) = U(2)
      DFDP(3,2) = 1.0d0
      DFDP(3,3) = -U(3)"""


def roessler_start(a: str, b: str, c: str) -> str:
    """STPNT's body: the parameters (Fortran literals, e.g. '-0.1d0') and the equilibrium
    near the origin, (a z, -z, z) with z = (c - sqrt(c^2 - 4 a b)) / (2 a); declares Z."""
    return f"""      PAR(1) = {a}
      PAR(2) = {b}
      PAR(3) = {c}
      Z = (PAR(3) - SQRT(PAR(3)**2 - 4.0d0*PAR(1)*PAR(2))) / (2.0d0*PAR(1))
      U(1) = PAR(1)*Z
      U(2) = -Z
      U(3) = Z"""


def have_o2_build() -> bool:
    """Is the -O2 AUTO build there (and gfortran to link against it)?"""
    return ((O2_BUILD / "lib" / "libbifpy.a").exists()
            and (O2_BUILD / "native" / "main.o").exists() and shutil.which("gfortran") is not None)


def build_executable(source: str, name: str, work: Path) -> Path:
    """Compile the equations file ``source`` (text) as ``work/<name>.f90`` and link it with
    the -O2 AUTO build into ``work/auto_<name>``; return the executable."""
    lib, main = O2_BUILD / "lib" / "libbifpy.a", O2_BUILD / "native" / "main.o"
    if not lib.exists() or not main.exists():
        raise SystemExit(f"{lib} missing: run benchmarks/setup_auto.sh first")
    work.mkdir(parents=True, exist_ok=True)
    src, obj, exe = work / f"{name}.f90", work / f"{name}.o", work / f"auto_{name}"
    src.write_text(source)
    subprocess.run(["gfortran", "-O2", "-c", "-o", str(obj), str(src)], check=True, cwd=work)
    subprocess.run(["gfortran", "-O2", "-o", str(exe), str(main), str(obj), str(lib)],
                   check=True, cwd=work)
    return exe


def write_constants(path: Path, c: dict) -> None:
    """AUTO's constants file (fort.2) in the ``NAME = value`` form."""
    path.write_text("".join(f"{k} = {v!r}\n" for k, v in c.items()))


@dataclass(frozen=True)
class AutoRun:
    """One run of an AUTO executable: the least wall time and the least CPU time (user +
    system) [s] over the repeats, and the points of its fort.7 (:func:`parse_fort7`)."""

    wall: float
    cpu: float
    points: list


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run_auto(exe: Path, rundir: Path, c: dict, fort3: Path | None = None, repeat: int = 1,
             par: str = "a") -> AutoRun:
    """Run ``exe`` in a fresh ``rundir`` with constants ``c`` (and the restart file
    ``fort3``) ``repeat`` times; the points' continuation parameter is named ``par``."""
    if rundir.exists():
        shutil.rmtree(rundir)
    rundir.mkdir(parents=True)
    write_constants(rundir / "fort.2", c)
    if fort3 is not None:
        shutil.copy(fort3, rundir / "fort.3")
    wall = cpu = math.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), _children_cpu()
        r = subprocess.run([str(exe)], cwd=rundir, capture_output=True, text=True)
        w, u = time.perf_counter() - t0, _children_cpu() - c0
        if r.returncode != 0:
            raise RuntimeError(f"AUTO failed in {rundir}:\n{r.stdout}\n{r.stderr}")
        wall, cpu = min(wall, w), min(cpu, u)
    return AutoRun(wall, cpu, parse_fort7(rundir / "fort.7", par))


def parse_fort7(path: Path, par: str = "a") -> list[dict]:
    """The points of an AUTO fort.7: branch ``br``, point ``pt`` (negative: stable), type
    ``ty``, label ``lab``, the continuation parameter (key ``par``), the L2 norm ``l2``, the
    other columns ``u`` and the last column ``last``; ``stable``."""
    pts = []
    for ln in path.read_text().splitlines():
        tok = ln.split()
        if len(tok) < 6 or tok[0] == "0":
            continue
        vals = [float(t) for t in tok[4:]]
        pts.append({"br": int(tok[0]), "pt": int(tok[1]), "ty": int(tok[2]), "lab": int(tok[3]),
                    par: vals[0], "l2": vals[1], "u": vals[2:-1], "last": vals[-1],
                    "stable": int(tok[1]) < 0})
    return pts
