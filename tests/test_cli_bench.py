"""`dip bench performance` and the scenarios behind it (dip.benchmark.scenario): what the
command writes, what it refuses, the DFKI-format run read back and scored again, and each
scenario's values against the sources (../shared/DFKI.md, read here)."""

import csv
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dip
from dip import benchmark, cli, conventions
from dip.paper import reproduce

ROOT = Path(__file__).resolve().parents[1]
DFKI_MD = ROOT.parent / "shared" / "DFKI.md"
TABLES = ("performance.md", "performance.csv", "sim_swingup.csv")


def _main(capsys, *args):
    """``dip ARGS`` in this process: (exit status, stdout, stderr); argparse's own exits too."""
    try:
        code = cli.main(list(args))
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


def _reference_run(name, **knobs):
    sc = benchmark.scenario(name)
    traj = sc.simulate(dip.swing_up(sc.model, sc.u_max, **knobs))
    return sc, traj, sc.performance(traj)


# --------------------------------------------------------------------- what it writes


def test_the_command_writes_the_table_the_run_and_the_figure(tmp_path, capsys):
    out = tmp_path / "o"
    code, stdout, err = _main(capsys, "bench", "performance", "acrobot-v1", "--out", str(out))
    assert code == 0, err
    _, _, p = _reference_run("acrobot-v1")
    names = set(TABLES) | ({"timeseries.png"} if reproduce.have_matplotlib() else set())
    assert {f.name for f in out.iterdir()} == names
    # The CSV table holds every Performance field of this very run, each float exactly.
    with open(out / "performance.csv") as f:
        (row,) = list(csv.DictReader(f))
    assert row.pop("scenario") == "acrobot-v1" and row.pop("controller") == "swing-up"
    fields = p.as_dict()
    assert list(row) == list(fields)
    for k, v in fields.items():
        assert row[k] == (str(v) if isinstance(v, (bool, int)) else repr(v)), k
    md = (out / "performance.md").read_text()
    assert md in stdout
    assert "| success | True |" in md and f"| score_v1 | {p.score_v1:.4g} |" in md
    if reproduce.have_matplotlib():
        assert (out / "timeseries.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_without_matplotlib_the_tables_are_written_and_the_figure_is_said_skipped(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.setattr(reproduce, "have_matplotlib", lambda: False)
    out = tmp_path / "o"
    code, _, err = _main(capsys, "bench", "performance", "rods", "--out", str(out))
    assert code == 0, err
    assert {f.name for f in out.iterdir()} == set(TABLES)
    assert "figure skipped" in err and "matplotlib" in err


def test_the_lqr_catch_alone_does_not_swing_up_and_scores_zero(tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = _main(
        capsys, "bench", "performance", "acrobot-v1", "--controller", "lqr", "--out", str(out)
    )
    assert code == 0, err
    with open(out / "performance.csv") as f:
        (row,) = list(csv.DictReader(f))
    assert row["controller"] == "lqr" and row["success"] == "False"
    assert float(row["score_v1"]) == 0.0 and float(row["score_v2"]) == 0.0
    # It did act: the torque reached the limit; the elbow is the acrobot's driven joint.
    _, _, u = benchmark.read_dfki_csv(out / "sim_swingup.csv")
    assert np.all(u[:, 0] == 0.0) and np.abs(u[:, 1]).max() == 6.0


def test_list_names_every_scenario(capsys):
    code, stdout, _ = _main(capsys, "bench", "performance", "--list")
    assert code == 0
    listed = [ln.split()[0] for ln in stdout.splitlines()]
    assert tuple(listed) == benchmark.SCENARIOS


# ----------------------------------------------------------------- what it refuses


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["nope"], ["SCENARIO", "invalid choice", "'nope'", "acrobot-v1"]),
        ([], ["SCENARIO", "--list"]),
        (["acrobot-v1", "--controller", "pid"], ["--controller", "'pid'"]),
        (["acrobot-v1", "--rho", "abc"], ["--rho", "'abc'"]),
        (["acrobot-v1", "--rho", "inf"], ["--rho", "finite"]),
        # judged by dip.swing_up, reported in the command's words
        (["acrobot-v1", "--kd", "-1"], ["--kd = -1", ">= 0"]),
        (["acrobot-v1", "--hysteresis", "0.5"], ["--hysteresis"]),
        (["acrobot-v1", "--controller", "lqr", "--rho", "3"], ["--rho", "swing-up", "lqr"]),
    ],
)
def test_bad_arguments_exit_2_naming_them_and_write_nothing(tmp_path, capsys, args, words):
    out = tmp_path / "o"
    code, stdout, err = _main(capsys, "bench", "performance", *args, "--out", str(out))
    assert code == 2, (code, err)
    assert "Traceback" not in err and "error:" in err
    for w in words:
        assert w in err, (w, err)
    assert not out.exists()
    assert "wrote" not in stdout


def test_a_bad_scenario_name_from_the_shell_exits_2(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "dip", "bench", "performance", "acrobot-v9"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert res.returncode == 2 and "invalid choice: 'acrobot-v9'" in res.stderr
    assert "Traceback" not in res.stderr and list(tmp_path.iterdir()) == []


def test_existing_files_are_refused_without_force_and_replaced_with_it(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "performance.md").write_text("mine")
    args = ["bench", "performance", "acrobot-v1", "--out", str(out)]
    code, _, err = _main(capsys, *args)
    assert code == 2 and "performance.md" in err and "--force" in err
    assert [f.name for f in out.iterdir()] == ["performance.md"]
    assert (out / "performance.md").read_text() == "mine"
    code, _, err = _main(capsys, *args, "--force")
    assert code == 0, err
    assert (out / "performance.md").read_text().startswith("# acrobot-v1, swing-up")
    # renamed into place: no temporary file is left behind
    assert not [f for f in out.iterdir() if f.name.startswith(".")]


def test_bench_refuses_an_out_that_is_a_file(tmp_path, capsys):
    out = tmp_path / "o"
    out.write_text("")
    code, _, err = _main(capsys, "bench", "performance", "rods", "--out", str(out))
    assert code == 2 and "is a file" in err


# ------------------------------------------------------------ the run in DFKI's terms


def test_the_dfki_csv_reads_back_to_the_same_rows_and_the_same_score(tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = _main(capsys, "bench", "performance", "pendubot-v1", "--out", str(out))
    assert code == 0, err
    sc, traj, p = _reference_run("pendubot-v1")
    path = out / "sim_swingup.csv"
    header = path.read_text().splitlines()[0]
    assert header == "time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2"
    # DFKI's rows: every sample but the final state, in DFKI's convention, bit for bit.
    raw = np.loadtxt(path, delimiter=",", skiprows=1)
    assert raw.shape == (len(traj) - 1, 7) == (5000, 7)
    assert np.array_equal(raw[:, 0], traj.t[:-1])
    assert np.array_equal(raw[:, 1:5], conventions.state_to_dfki(traj.x[:-1]))
    assert np.array_equal(raw[:, 5:7], traj.torque[:-1])
    assert np.all(raw[0, 1:5] == 0.0)  # DFKI's start: hanging at rest is q = 0
    # read_dfki_csv: the same rows in dip's terms (the conversion back is the only change).
    t, x, u = benchmark.read_dfki_csv(path)
    assert np.array_equal(t, traj.t[:-1]) and np.array_equal(u, traj.torque[:-1])
    assert np.array_equal(x, conventions.state_from_dfki(conventions.state_to_dfki(traj.x[:-1])))
    l1, l2 = sc.model.lengths
    again = benchmark.performance_of_rows(t, x, u, l1=l1, l2=l2).as_dict()
    # Every figure of times, torques and tip heights is the same to the bit; the energy sums
    # |dq u| over the joints, each dq from up to four angles a round trip moves by 1 ulp of
    # the largest angle, plus the rounding of the differences: 8 ulp per row and joint.
    want = p.as_dict()
    energy = want.pop("energy"), again.pop("energy")
    assert again == want
    q = conventions.state_to_dfki(traj.x)
    ulp = np.spacing(max(np.abs(q[:, :2]).max(), np.abs(traj.x[:, [0, 2]]).max()))
    assert abs(energy[1] - energy[0]) <= 8 * ulp * np.abs(u).sum()


def test_write_dfki_csv_refuses_a_run_without_rows(tmp_path):
    sc = benchmark.scenario("rods")
    two = dip.simulate(sc.model, list(sc.x0), sc.dt, sc.dt)
    benchmark.write_dfki_csv(tmp_path / "one.csv", two)  # two samples: one row
    assert len(benchmark.read_dfki_csv(tmp_path / "one.csv")[0]) == 1

    def fails(t, x):
        raise RuntimeError("at the first sample")

    with pytest.raises(dip.ControllerError) as e:
        dip.simulate(sc.model, list(sc.x0), 1.0, sc.dt, controller=fails)
    assert len(e.value.trajectory) == 1
    with pytest.raises(dip.InvalidParameterError, match="invalid traj: 1 sample"):
        benchmark.write_dfki_csv(tmp_path / "none.csv", e.value.trajectory)
    assert not (tmp_path / "none.csv").exists()


# ------------------------------------------------------------------ the scenarios


def _dfki_md():
    return DFKI_MD.read_text()


def _boards():
    """DFKI.md section 5's board table: {board: (acrobot set, pendubot set, T seconds)}."""
    rows = re.findall(
        r"^\| (v\d) \| ([A-Z.0-9]+)/model_([0-9.]+) \| ([A-Z.0-9]+)/model_([0-9.]+) \| (\d+) s \|",
        _dfki_md(),
        flags=re.MULTILINE,
    )
    return {b: ((d1, m1), (d2, m2), float(t)) for b, d1, m1, d2, m2, t in rows}


def _coefficients_without_rotors():
    """DFKI.md section 2's table of dip coefficients (Ir = 0): {(design, model): p1..p5}."""
    table = {}
    for m in re.finditer(
        r"^\| ([A-Za-z.0-9]+)/([h0-9.]+)((?:, [0-9.]+)?) \|(.*)$", _dfki_md(), re.MULTILINE
    ):
        cells = [c.strip() for c in m[4].split("|")]
        try:
            p = [float(c) for c in cells[:5]]
        except ValueError:
            continue
        for model in [m[2], *(v.strip() for v in m[3].split(",") if v.strip())]:
            table[(m[1], model)] = p
    return table


def _identified():
    """DFKI.md section 3's parameter table: {(design, model): {column: value}}."""
    text = _dfki_md()
    head = re.search(r"^\| design \| model \|(.*)\|$", text, re.MULTILINE)
    cols = [c.strip() for c in head[1].split("|")]
    out = {}
    for m in re.finditer(r"^\| ([A-Za-z.0-9]+) \| ([h0-9.]+) \|(.*)\|$", text, re.MULTILINE):
        cells = [c.strip() for c in m[3].split("|")]
        if len(cells) == len(cols):
            out[(m[1], m[2])] = dict(zip(cols, map(float, cells)))
    return out


def test_the_dfki_scenarios_are_the_boards_of_dfki_md():
    text = _dfki_md()
    # "All boards: RK4, dt 0.002 s, t0 = 0, x0 = 0, goal [π,0,0,0]; Ir, b1, b2, cf1, cf2 set
    # to 0; acrobot tl = [0, 6] N m, pendubot [6, 0]."
    rule = re.search(r"All boards: RK4, dt ([0-9.]+) s, t0 = 0, x0 = 0", text)
    assert rule and "Ir, b1, b2, cf1, cf2 set to 0" in text
    assert "acrobot tl = [0, 6] N m, pendubot [6, 0]" in text
    boards = _boards()
    assert set(boards) >= {"v1", "v2"}
    no_rotors = _coefficients_without_rotors()
    for board in ("v1", "v2"):
        acro, pendu, t_final = boards[board]
        for robot, (design, model), driven in (
            ("acrobot", acro, "elbow"),
            ("pendubot", pendu, "shoulder"),
        ):
            sc = benchmark.scenario(f"{robot}-{board}")
            assert sc.name == f"{robot}-{board}" and f"design_{design}/model_{model}" in (
                sc.description
            )
            assert sc.dt == float(rule[1]) and sc.t_end == t_final and sc.t_final == t_final
            assert sc.u_max == 6.0 and sc.model.actuated == driven
            assert np.array_equal(conventions.state_to_dfki(np.array(sc.x0)), np.zeros(4))
            assert sc.boards == (("v1", "v2") if board == "v1" else ("v2",))
            # Ir, b, cf zero: no rotor term, no friction; p1..p5 the printed Ir = 0 row.
            m = sc.model
            assert m.p6 == 0.0 and np.all(m.friction == 0.0) and np.all(m.coulomb == 0.0)
            np.testing.assert_allclose(m.coefficients, no_rotors[(design, model)], rtol=5e-6)
            assert sum(m.lengths) == pytest.approx(0.5)


@pytest.mark.parametrize(("design", "model"), [("C.0", "3.0"), ("A.0", "2.0"), ("C.1", "1.0")])
def test_the_board_model_is_the_identified_set_with_its_rotors_removed(design, model):
    """The scenario loads DFKI's ``.1`` file for each board set: it must be the set itself
    with Ir, b, cf zeroed, which DFKI.md's rotor terms (section 2) and the set's Ir, gr
    (section 3) tell: p1 loses (2 gr^2 + 2 gr + 1) Ir, p2 gr^2 Ir, p6 is -(gr^2 + gr) Ir."""
    name = {"C.0": "acrobot-v1", "A.0": "pendubot-v1", "C.1": "acrobot-v2"}[design]
    sc = benchmark.scenario(name)
    full = dip.Model.dfki(design, model)
    par = _identified()[(design, model)]
    ir, gr = par["Ir"], par["gr"]
    assert ir > 0 and par["b1"] + par["b2"] + par["cf1"] + par["cf2"] > 0  # the set has them
    p, q = full.coefficients, sc.model.coefficients
    # Ir is printed to 5 significant digits
    assert (p[0] - q[0]) / (2 * gr**2 + 2 * gr + 1) == pytest.approx(ir, rel=1e-4)
    assert (p[1] - q[1]) / gr**2 == pytest.approx(ir, rel=1e-4)
    assert -full.p6 / (gr**2 + gr) == pytest.approx(ir, rel=1e-4)
    assert np.array_equal(p[2:], q[2:]) and full.lengths == sc.model.lengths
    # DFKI's own simplified file of the set is the same robot.
    _, (file_design, file_model), _ = benchmark._DFKI_BOARDS[name]
    np.testing.assert_allclose(
        dip.Model.dfki(file_design, file_model).coefficients, q, rtol=1e-12, atol=0.0
    )


def test_the_other_scenarios_are_the_presets_swing_up_is_tested_on():
    hanging = (-np.pi, 0.0, -np.pi, 0.0)
    expected = {
        "drake-acrobot": (dip.Model.drake_acrobot().with_actuation("elbow"), 20.0),
        "rods": (dip.Model.uniform_rods(1.0, 1.0, 1.0, 1.0), 15.0),
        "human-arm": (dip.Model.human_arm(1.8, 75.0), 10.0),
    }
    for name, (model, u_max) in expected.items():
        sc = benchmark.scenario(name)
        assert sc.model == model and sc.u_max == u_max, name
        assert (sc.dt, sc.t_end, sc.t_final, sc.x0, sc.boards) == (2e-3, 10.0, 10.0, hanging, ())
    assert set(benchmark.SCENARIOS) == {
        "acrobot-v1", "pendubot-v1", "acrobot-v2", "pendubot-v2", *expected
    }  # fmt: skip


def test_an_unknown_scenario_is_named_with_the_choices():
    with pytest.raises(dip.InvalidParameterError, match=r"invalid name = 'x'.*acrobot-v1"):
        benchmark.scenario("x")


# ------------------------------------------------------------------------ the README


def _readme_section():
    text = (ROOT / "README.md").read_text()
    return text[text.index("## Swing-up") : text.index("## Speed")]


def test_the_readmes_commands_parse_and_its_table_is_what_they_print(tmp_path, capsys):
    section = _readme_section()
    shell = re.findall(r"```sh\n(.*?)```", section, flags=re.DOTALL)
    commands = [
        shlex.split(ln, comments=True)[1:]
        for b in shell
        for ln in b.splitlines()
        if ln.startswith("dip ")
    ]
    assert commands, "the Swing-up section shows the command"
    for words in commands:
        cli.build_parser().parse_args(words)
    # The table: one column per run the README names, rows by figure, DFKI's entry beside.
    rows = {}
    for ln in section.splitlines():
        cells = [c.strip() for c in ln.strip().strip("|").split("|")]
        if ln.startswith("| ") and len(cells) > 2:
            rows[cells[0]] = cells[1:]
    runs = {
        "acrobot-v1": {},
        "pendubot-v1": {},
    }
    head = rows["figure"]
    for label, knobs in runs.items():
        col = head.index(f"`{label}`")
        _, _, p = _reference_run(label.split()[0], **knobs)
        for name, v in p.as_dict().items():
            key = next((k for k in rows if k.split(",")[0] == name), None)
            if key is not None:
                assert rows[key][col] == cli._fmt(v), (label, name)
