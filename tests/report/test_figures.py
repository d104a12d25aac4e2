"""Figures, performance profiles and the report page (aros_bench.report.figures / profiles / page)."""

import math
import re

import matplotlib
import numpy as np
import pytest
from support.cli import aros, assert_one_line_exit_2

matplotlib.use("Agg")


import matplotlib.image as mpimg

from aros_bench.errors import UserError
from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.report import figures, profiles
from aros_bench.report.lookup import find_record
from aros_bench.report.page import best_motion_records, markdown_to_html, write_report
from aros_bench.store.reading import read_records

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_png(path, min_side=300):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, path
    image = mpimg.imread(path)
    assert image.ndim == 3 and min(image.shape[:2]) >= min_side, (path, image.shape)
    rgb = image[..., :3]
    assert float(rgb.std()) > 0.02, f"{path} is one flat colour"
    assert len(np.unique(rgb.reshape(-1, 3)[::97], axis=0)) > 20, f"{path} has almost no colours"


def assert_pdf(path):
    data = path.read_bytes()
    assert data.startswith(b"%PDF") and len(data) > 2000, path
    assert b"%%EOF" in data[-1024:]


# ------------------------------------------------------------------------------------- the profile


def test_performance_profile_hand_worked():
    """Four instances, three solvers; None, NaN and a missing entry mean 'not solved'.

        p1: A 1,  B 2,   C 4    → best 1:   r = A 1, B 2, C 4
        p2: A 3,  B 1.5, C NaN  → best 1.5: r = A 2, B 1, C ∞
        p3: A ∞,  B None, C ∞   → nobody:   r = ∞, ∞, ∞ (p3 stays in n_p = 4)
        p4: A 10, B —,   C 5    → best 5:   r = A 2, B ∞, C 1
    taus = {1, 2, 4};  ρ_A = (1/4, 3/4, 3/4), ρ_B = (1/4, 2/4, 2/4), ρ_C = (1/4, 1/4, 2/4).
    """
    times = {
        "A": {"p1": 1.0, "p2": 3.0, "p3": math.inf, "p4": 10.0},
        "B": {"p1": 2.0, "p2": 1.5, "p3": None},
        "C": {"p1": 4.0, "p2": float("nan"), "p3": math.inf, "p4": 5.0},
    }
    taus, fractions = profiles.performance_profile(times)
    assert taus.tolist() == [1.0, 2.0, 4.0]
    assert fractions["A"].tolist() == [0.25, 0.75, 0.75]
    assert fractions["B"].tolist() == [0.25, 0.50, 0.50]
    assert fractions["C"].tolist() == [0.25, 0.25, 0.50]


def test_performance_profile_edges():
    taus, fractions = profiles.performance_profile({"A": {"p": 0.0}, "B": {"p": 0.0}})
    assert taus.tolist() == [1.0] and fractions["A"].tolist() == [1.0] == fractions["B"].tolist()
    taus, fractions = profiles.performance_profile({"A": {"p": math.inf}})
    assert taus.tolist() == [1.0] and fractions["A"].tolist() == [0.0]


def _record(solver, problem, dt, status, cpu, objective, collision_free=True):
    part = "b" if dt else "a"
    return {
        "problem": problem,
        "part": part,
        "dt": dt,
        "solver": solver,
        "status": status,
        "cpu_s": cpu,
        "objective": objective,
        "collision_free": collision_free if part == "b" else None,
        "max_violation": 0.0,
        "feas_tol": 1e-6,
        "start": 0,
        "repeat": 0,
        "M": 45,
        "jobs": 1,
        "x": None if objective is None else [0.0] * 11,  # a shown objective comes with its point
    }


def test_times_and_objectives_from_records():
    records = [
        _record("ipopt", "P1a", None, "optimal", 2.0, 1.0),
        _record("snopt", "P1a", None, "optimal", 1.0, 3.0),
        _record("ipopt", "P1b", 0.1, "optimal", 4.0, 0.5, collision_free=False),
        _record("snopt", "P1b", 0.1, "failed", 1.0, None),
    ]
    p1a, p1b = (("P1a", None, "fixed"), 0), (("P1b", 0.1, "fixed"), 0)  # (instance, start) pairs
    times = profiles.performance_times(records)
    assert times["ipopt"] == {p1a: 2.0, p1b: math.inf}  # optimal but colliding (°): a failure
    assert times["snopt"] == {p1a: 1.0, p1b: math.inf}
    best, relative = profiles.relative_objectives(records)
    assert best == {p1a: 1.0}  # nobody solved P1b collision-free
    assert relative["snopt"] == {p1a: 3.0}
    assert relative["ipopt"] == {p1a: 1.0}


# --------------------------------------------------------------------------------- motion figures


@pytest.fixture(scope="module")
def p1b():
    scene, part = resolve_scene("P1b", None, None)
    instance = resolve_instance(scene, part, 0.1)
    rng = np.random.default_rng(1)
    theta_b = scene.robot.theta_home_rad + rng.normal(0.0, 0.15, 11)
    theta_b[7] = 0.0
    return instance, theta_b


def test_motion_numbers(p1b):
    instance, theta_b = p1b
    data = figures.motion(instance, theta_b)
    assert data.taus[0] == 0.0 and data.taus[-1] == 1.0
    assert data.theta.shape == (11, data.taus.size) and data.hand.shape == (3, data.taus.size)
    # the hand starts at rest at the home posture and ends at rest on the final posture
    assert np.allclose(data.hand[:, 0], (-220.0, 395.2, 1016.3), atol=0.1)
    assert data.speed[0] < 1.0 and data.speed[-1] < 1.0 and data.speed.max() > 100.0
    assert data.grid_hand.shape == (3, instance.grid.n_steps - 1)
    # the clash mask agrees with the dense check
    assert data.clash.any() == (not data.dense.collision_free)


def test_motion_figures_are_valid_images(p1b, tmp_path):
    instance, theta_b = p1b
    paths = figures.motion_figures(instance, theta_b, "test-solver", tmp_path)
    assert set(paths) == {"scene", "joints", "speed", "margins"}
    for png, pdf in paths.values():
        assert png.name.startswith("P1b_dt0.1_test-solver_")
        assert_png(png)
        assert_pdf(pdf)


def test_profile_and_objective_figures(tmp_path):
    records = [
        _record(s, p, dt, "optimal", cpu, f)
        for s, base in (("ipopt", 1.0), ("snopt", 2.0), ("scipy-slsqp", 0.5))
        for (p, dt, cpu, f) in (("P1a", None, base, 1.0 * base), ("P1b", 0.1, 3 * base, 0.02 + base))
    ]
    records.append(_record("bonmin", "P1a", None, "local_infeasibility", 0.1, 9.0))
    for paths in (
        profiles.profile_figure(records, tmp_path / "profile"),
        profiles.objective_figure(records, tmp_path / "objective"),
    ):
        assert_png(paths[0])
        assert_pdf(paths[1])


# --------------------------------------------------------------------------- a tiny run and report


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    config = folder / "tiny.toml"
    config.write_text('problems = ["P1a", "P3b"]\ndts = [0.1]\nsolvers = ["ipopt", "scipy-slsqp"]\n')
    out = folder / "out"
    result = aros("bench", "--config", config, "--out", out)
    assert result.code == 0, result.output
    return out


def test_report_links_only_images_that_exist(tiny_run, tmp_path):
    page = tmp_path / "appendix" / "report.md"
    written = write_report(tiny_run, page)
    assert written[0] == page and written[1] == page.with_suffix(".html")
    text = page.read_text()
    assert "**Table 1.**" in text and "**Table 2.**" in text
    assert "P3b, Δ = 0.1" in text
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    links = re.findall(r"(?<!!)\[PDF\]\(([^)]+)\)", text)
    assert len(images) == 2 + 4  # profile, objective, and the one Pb motion (4 figures)
    for link in images + links:
        assert not link.startswith("/"), link  # relative, so page and folder move together
        assert (page.parent / link).is_file(), link
    for link in images:
        assert_png(page.parent / link)
    html = page.with_suffix(".html").read_text()
    sources = re.findall(r'<img src="([^"]+)"', html)
    assert sources == images
    assert html.count("<table>") == 4  # Table 1, Table 2 in one half (two problems or fewer), CPU split, SGM
    assert "## Shifted geometric mean of CPU time" in text
    assert text.index("## Performance profiles") < text.index("## Shifted geometric mean")
    for path in written[2:]:
        assert path.is_file() and path.stat().st_size > 0


def test_report_command_default_page(tiny_run):
    result = aros("report", tiny_run)
    assert result.code == 0, result.output
    assert (tiny_run / "report.md").is_file() and (tiny_run / "report.html").is_file()
    assert (tiny_run / "report-figures" / "profile_cpu.png").is_file()


def test_report_bad_input(tmp_path):
    with pytest.raises(UserError, match="no run directory"):
        write_report(tmp_path / "missing")
    with pytest.raises(UserError, match="no records"):
        write_report(tmp_path)


def test_plot_from_run_record(tiny_run, tmp_path):
    args = ["--problem", "P3b", "--dt", "0.1", "--solver", "scipy-slsqp", "--run", tiny_run]
    result = aros("plot", *args, "--out", tmp_path)
    assert result.code == 0, result.output
    for kind in ("scene", "joints", "speed"):
        assert_png(tmp_path / f"P3b_dt0.1_scipy-slsqp_{kind}.png")
        assert_pdf(tmp_path / f"P3b_dt0.1_scipy-slsqp_{kind}.pdf")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--problem", "P1a"], "Pb motion"),
        (["--problem", "P3b"], "needs --dt"),
        (["--problem", "P3b", "--dt", "0.07"], "does not divide"),
        (["--problem", "P3b", "--dt", "0.1", "--solver", "no-such-solver"], "unknown solver"),
        (["--problem", "P3b", "--dt", "0.05", "--run", "RUN"], "no record of P3b Δ=0.05"),
        (
            ["--problem", "P3b", "--dt", "0.1", "--run", "RUN", "--solver", "snopt"],
            "no record of P3b with solver",
        ),
        (["--problem", "P3b", "--dt", "0.1", "--run", "MISSING"], "no run directory"),
    ],
    ids=[
        "pa",
        "no-dt",
        "dt-not-a-divisor",
        "no-such-solver",
        "no-record-at-dt",
        "no-record-of-solver",
        "no-run",
    ],
)
def test_plot_bad_input(tiny_run, tmp_path, args, message):
    args = [str(tiny_run) if a == "RUN" else str(tmp_path / "missing") if a == "MISSING" else a for a in args]
    assert_one_line_exit_2(aros("plot", *args, "--out", tmp_path), message)  # a UserError's one line
    assert not list(tmp_path.glob("*.png"))


def test_find_record_and_best_motion(tiny_run):
    records = read_records(tiny_run)
    scene, _ = resolve_scene("P3b", None, None)
    record = find_record(records, "P3b", scene.sha256, 0.1, "ipopt")
    assert record["solver"] == "ipopt" and record["dt"] == 0.1
    with pytest.raises(UserError, match="another scene file"):
        find_record(records, "P3b", "0" * 64, 0.1, "ipopt")
    chosen = best_motion_records(records)
    assert list(chosen) == [("P3b", 0.1)]
    optimal = [r for r in records if r["problem"] == "P3b" and r["status"] == "optimal"]
    pool = [r for r in optimal if r["collision_free"]] or optimal
    if pool:  # collision-free first, then the lowest objective
        assert chosen[("P3b", 0.1)]["objective"] == pytest.approx(min(r["objective"] for r in pool), abs=2e-6)
    else:
        assert chosen[("P3b", 0.1)] is None


def test_markdown_to_html_subset():
    html = markdown_to_html(
        "# T\n\n| a | b |\n| - | -: |\n| **1** | 2\\|3 |\n\n\\# note `x<y`\n\n![alt](f.png)\n"
    )
    assert "<h1>T</h1>" in html
    assert '<td><strong>1</strong></td>\n<td style="text-align:right">2|3</td>' in html
    assert "<p># note <code>x&lt;y</code></p>" in html
    assert '<img src="f.png" alt="alt" />' in html


def test_report_without_figures_keeps_the_tables_and_draws_nothing(tmp_path):
    """Item 13: `report --no-figures`: the page in seconds, every section but the figures."""
    page = tmp_path / "r.md"
    assert aros("report", "results/paper", "--out", page, "--no-figures").code == 0
    text = page.read_text()
    assert "## Tables 1–2" in text and "Shifted geometric mean" in text
    assert "![" not in text and "Not drawn (`report --no-figures`)" in text
    assert not (tmp_path / "r-figures").exists() or not any((tmp_path / "r-figures").iterdir())
    # item 13: a contents line whose links reach the page's sections, in Markdown and HTML alike
    from aros_bench.report.page import heading_slug

    contents = next(line for line in text.splitlines() if line.startswith("**Contents:**"))
    sections = [line[3:] for line in text.splitlines() if line.startswith("## ")]
    assert contents.count("](#") == len(sections) > 3
    html = page.with_suffix(".html").read_text()
    assert all(f'<h2 id="{heading_slug(title)}"' in html for title in sections)
    assert heading_slug("Tables 1–2") == "tables-12" and heading_slug("Motions (Pb)") == "motions-pb"
