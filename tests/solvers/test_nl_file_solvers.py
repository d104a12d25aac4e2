"""The solvers that read the problem as an .nl file: scip (pyscipopt) and ampl:<exe> (ripopt, couenne,
and fake executables for the timeout and the no-.sol paths)."""

import os
import time
from pathlib import Path

import numpy as np
import pytest
from support.cli import aros
from support.hs071 import F_STAR, hs071
from support.interruptible import wait_for

from aros_bench.errors import UserError
from aros_bench.solvers import ampl, scip
from aros_bench.solvers.ampl import AmplSolver, ampl_solver, read_sol
from aros_bench.solvers.base import Claim, Limits
from aros_bench.store.reading import read_records

TOL = 1e-6
X_STAR = np.array([1.0, 4.7429994, 3.8211503, 1.3794082])


@pytest.fixture(scope="module")
def nlp():
    return hs071()


def usable(solver):
    ok, why = solver.available()
    if not ok:
        pytest.skip(f"{solver.name}: {why}")
    return solver


def solve(solver, nlp, tmp_path, time_s=30.0, **options):
    limits = Limits(time_s=time_s, log_path=tmp_path / f"{solver.name.replace(':', '_')}.log")
    return solver.solve(nlp, solver.options.merge(solver.name, options), limits)


def feasible(nlp, x) -> bool:
    g = nlp.g(x)
    return bool(
        np.all(x >= nlp.lbx - TOL) and np.all(x <= nlp.ubx + TOL)
        and np.all(g >= nlp.lbg - TOL) and np.all(g <= nlp.ubg + TOL)
    )  # fmt: skip


def fake_executable(folder: Path, name: str, body: str) -> str:
    path = folder / name
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    return name


def gone(pid: int) -> bool:
    """No such process, or only a zombie waiting to be reaped."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return True
    return stat.rsplit(")", 1)[1].split()[0] in ("Z", "X")


def test_registration():
    found = {}
    for module in (scip, ampl):
        module.register_all(found.__setitem__)
    assert set(found) == {"scip", "couenne"}
    assert (found["scip"]().family, found["couenne"]().family) == ("scip", "ampl")
    assert found["couenne"]().name == "couenne"
    assert ampl_solver("ipopt") is None
    solver = ampl_solver("ampl:ripopt")
    assert (solver.name, solver.family, solver.executable) == ("ampl:ripopt", "ampl", "ripopt")


def test_options():
    assert scip.Scip().options.merge("scip", {}) == {"gap": 1e-4}
    with pytest.raises(UserError):
        scip.Scip().options.merge("scip", {"tol": 1e-6})
    options = AmplSolver("ripopt").options
    assert options.merge("ampl:ripopt", {"tol": 1e-9, "print_level": 3}) == {"tol": 1e-9, "print_level": 3}
    for bad in ("a b", "a=b", ""):
        with pytest.raises(UserError):
            options.merge("ampl:ripopt", {bad: 1})


def test_scip_hs071(nlp, tmp_path):
    solver = usable(scip.Scip())
    assert "pyscipopt" in solver.version()
    result = solve(solver, nlp, tmp_path)
    assert result.claim == Claim.CONVERGED, result.solver_status
    assert abs(nlp.f(result.x) - F_STAR) <= 1e-6 * F_STAR
    assert feasible(nlp, result.x)
    assert result.primal_bound is not None and result.dual_bound is not None and result.gap is not None
    assert abs(result.primal_bound - F_STAR) <= 1e-6 * F_STAR
    assert result.primal_bound >= result.dual_bound - 1e-9
    assert result.gap <= 1e-4
    assert result.iterations >= 1  # nodes
    assert (tmp_path / "scip.log").stat().st_size > 0


def test_scip_stops_at_the_cpu_watch_not_only_at_its_own_user_time_clock(nlp, tmp_path, monkeypatch):
    """The watch (scip.watch) stops SCIP when the process has spent its limit in user + system
    time, which RLIMIT_CPU counts and SCIP's own clock does not: here a budget spent at once must
    interrupt SCIP at its first event, long before its own 30 s limit, and the claim be
    time_limit."""

    class SpentAtOnce(scip.CpuBudget):
        def spent(self) -> bool:
            self.ran_out = True
            return True

    monkeypatch.setattr(scip, "CpuBudget", SpentAtOnce)
    result = solve(usable(scip.Scip()), nlp, tmp_path, time_s=30.0)
    assert (result.claim, result.solver_status) == (Claim.TIME_LIMIT, "userinterrupt")


def test_ripopt_hs071(nlp, tmp_path):
    solver = usable(AmplSolver("ripopt"))
    assert solver.version().startswith("ripopt")
    result = solve(solver, nlp, tmp_path, tol=1e-8)
    assert result.claim == Claim.CONVERGED, result.solver_status
    assert "solve_result_num 0" in result.solver_status
    assert abs(nlp.f(result.x) - F_STAR) <= 1e-6 * F_STAR
    assert feasible(nlp, result.x)
    assert np.allclose(result.x, X_STAR, atol=1e-4)  # in nlp.var_names order
    assert (tmp_path / "ampl_ripopt.log").stat().st_size > 0


def test_missing_executable(nlp, tmp_path):
    solver = AmplSolver("no-such-exe")
    ok, why = solver.available()
    assert not ok and "no-such-exe" in why
    assert solver.version() is None
    couenne = AmplSolver("couenne", name="couenne")
    if not couenne.available()[0]:
        assert "couenne" in couenne.available()[1]


def test_timeout_kills_the_process(nlp, tmp_path, monkeypatch):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    name = fake_executable(
        bin_dir,
        "aros-fake-sleeper",
        f'echo $$ > "{tmp_path}/sh.pid"\nsleep 30 &\necho $! > "{tmp_path}/sleep.pid"\nwait\n',
    )
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}")
    solver = AmplSolver(name)
    assert solver.available() == (True, "")
    start = time.perf_counter()
    result = solver.solve(nlp, solver.options.merge(solver.name, {}), Limits(time_s=0.5))
    assert time.perf_counter() - start < 5.0
    assert result.claim == Claim.TIME_LIMIT and result.x is None
    pids = [int((tmp_path / f"{which}.pid").read_text()) for which in ("sh", "sleep")]
    wait_for("the executable and its child to die with the solve", lambda: all(map(gone, pids)), timeout_s=60)


@pytest.mark.parametrize("with_log", [True, False])
def test_no_sol_file_is_a_failure(nlp, tmp_path, monkeypatch, with_log):
    name = fake_executable(tmp_path, "aros-fake-crash", 'echo "fake: cannot read the problem" >&2\nexit 3\n')
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ.get('PATH', '')}")
    solver = AmplSolver(name)
    log = tmp_path / "crash.log" if with_log else None
    result = solver.solve(nlp, {}, Limits(time_s=10.0, log_path=log))
    assert result.claim == Claim.FAILED and result.x is None
    assert "exit code 3" in result.message
    if with_log:
        assert "fake: cannot read the problem" in result.message


def test_read_sol(tmp_path):
    sol = tmp_path / "p.sol"
    sol.write_text(
        "\nsome solver: Maximum CPU Time Exceeded\n\nOptions\n3\n1\n1\n0\n2\n2\n3\n3\n0.5\n-0.5\n"
        "1\n2\n3\nobjno 0 401\n"
    )
    parsed = read_sol(sol)
    assert parsed.primals == [1.0, 2.0, 3.0] and parsed.solve_result_num == 401
    assert ampl.claim_of(401, parsed.message) == Claim.TIME_LIMIT
    assert ampl.claim_of(400, "Maximum Iterations Exceeded") == "iteration_limit"
    assert [ampl.claim_of(n, "") for n in (0, 100, 200, 300, 500)] == [
        Claim.CONVERGED, "acceptable", "infeasible", Claim.FAILED, Claim.FAILED,
    ]  # fmt: skip


def test_scip_p1a(p1a_nlp, tmp_path):
    """Any claim, no exception. A 3 s limit, not 20 s: SCIP's root multistart heuristic does not
    check the time limit (here it overran 20 s limits by 1-19 s, 10 s ones by 6-12 s, 3 s by 3 s),
    and the claim is not what is checked."""
    solver = usable(scip.Scip())
    start = time.perf_counter()
    result = solve(solver, p1a_nlp, tmp_path, time_s=3.0)
    elapsed = time.perf_counter() - start
    assert result.claim in tuple(Claim)
    assert result.x is None or len(result.x) == p1a_nlp.n
    print(
        f"scip P1a: claim {result.claim} ({result.solver_status}), "
        f"f {p1a_nlp.f(result.x) if result.x is not None else None}, primal {result.primal_bound}, "
        f"dual {result.dual_bound}, gap {result.gap}, nodes {result.iterations}, {elapsed:.1f} s"
    )


def test_read_sol_what_pyomo_refuses(tmp_path):
    """Executables that write no Options block, or an objno line without its code, are still read."""
    no_options = tmp_path / "a.sol"
    no_options.write_text("old solver: done\n\n2\n2\n3\n3\n0.5\n-0.5\n1\n2\n3\nobjno 0 0\n")
    parsed = read_sol(no_options)
    assert parsed.primals == [1.0, 2.0, 3.0] and parsed.solve_result_num == 0
    assert parsed.message == "old solver: done"
    short_objno = tmp_path / "b.sol"
    short_objno.write_text("s: done\n\nOptions\n3\n1\n1\n0\n0\n0\n2\n2\n4\n5\nobjno 0\n")
    parsed = read_sol(short_objno)
    assert parsed.primals == [4.0, 5.0] and parsed.solve_result_num is None
    garbage = tmp_path / "c.sol"
    garbage.write_text("this is not a sol file\n")
    with pytest.raises(ValueError):
        read_sol(garbage)


def test_ampl_solver_given_by_path_runs_and_logs(tmp_path):
    exe = tmp_path / "bin dir" / "fake-solver"
    exe.parent.mkdir()
    # an AMPL-protocol solver that hands the start back as its answer: one .sol, solve_result_num 0
    exe.write_text(
        "#!/bin/sh\n[ \"$1\" = problem.nl ] || { echo 'fake 1.0'; exit 0; }\n"
        "n=$(sed -n 2p problem.nl | awk '{print $1}')\n"
        "{ printf 'fake: done\\n\\nOptions\\n3\\n1\\n1\\n0\\n0\\n0\\n%s\\n%s\\n' $n $n\n"
        "  i=0; while [ $i -lt $n ]; do echo 0; i=$((i+1)); done; echo 'objno 0 0'; } > problem.sol\n"
    )
    exe.chmod(0o755)
    out = tmp_path / "out"
    assert aros("run", "--problem", "P1a", "--solver", f"ampl:{exe}", "--out", out, "--json").code == 0
    (record,) = read_records(out)
    assert record["status"] != "error", record["message"]
    assert record["solver_status"].startswith("fake: done") and record["solver_version"] == "fake 1.0"
    logs = list((out / "logs").iterdir())
    assert len(logs) == 1 and logs[0].parent == out / "logs"
