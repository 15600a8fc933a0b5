"""The command line under ordinary mistakes: exit 2, one line naming the problem, never a traceback.

Also: output paths checked before any work, safe file names from a campaign's ``name``,
campaign size limits at load time, codegen prefixes and its manifest.
"""

from __future__ import annotations

import json

import pytest

from symadapt import codegen as cg
from symadapt.campaign import ConfigError, ConfigTypeError, limits, loads_config
from symadapt.cli import main
from symadapt.cli._io import inside, safe_name
from symadapt.errors import ValidationError

BASE = """
[campaign]
name = "t"
runs = 2
steps = 20
[[plants]]
theta = [-0.5]
b = 4.0
[[scenarios]]
setpoints = [[0, 1.0]]
[[laws]]
kind = "paper"
"""


def _toml(campaign: str = "", scenario: str = "", extra: str = "") -> str:
    return ("[campaign]\n" + campaign + "\n[[plants]]\ntheta = [-0.5]\nb = 4.0\n[[scenarios]]\n"
            "setpoints = [[0, 1.0]]\n" + scenario + "\n[[laws]]\nkind = \"paper\"\n" + extra)


def _corpus(tmp_path):
    """(argv, what the one-line message must contain) for ordinary mistakes."""
    afile = tmp_path / "afile"
    afile.write_text("x")
    bad = {
        "float_runs.toml": _toml("runs = 4.0"),
        "str_runs.toml": _toml('runs = "4"'),
        "table_list.toml": _toml(extra="[[laws]]\nkind = [\"paper\"]\n"),
        "huge_int.toml": _toml("runs = " + "9" * 400),
        "huge_runs.toml": _toml("runs = 1_000_000_000_000_000\nsteps = 100"),
        "sweeps.toml": _toml(scenario="\n".join(f"{k} = [{', '.join(str(0.1 * i) for i in range(1, 61))}]"
                                                for k in ("amplitude", "delta_max", "G", "omega"))),
        "big_bound.toml": _toml(scenario="delta_max = 1e308"),
        "bad_toml.toml": "[campaign\nruns = 2\n",
    }
    for name, text in bad.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "latin1.toml").write_bytes(b"[campaign]\nname = \"caf\xe9\"\n")
    good = tmp_path / "good.toml"
    good.write_text(BASE)
    out = str(tmp_path / "o")
    return [
        (["paper", "--out", out, "--steps", "0"], "--steps"),
        (["paper", "--out", out, "--steps", "-5"], "--steps"),
        (["paper", "--out", out, "--seed", "-1"], "--seed"),
        (["paper", "--out", out, "--steps", "1e3"], "--steps"),
        (["paper", "--out", out, "--steps", "99999999999999999999"], "--steps: expected an integer from 1 to"),
        (["paper", "--out", out, "--steps", "1000001"], "--steps: expected an integer from 1 to 1000000"),
        (["paper", "--out", str(afile)], "--out"),
        (["paper", "--out", str(afile / "sub")], "--out"),
        (["paper", "--out", "/dev/null/x"], "--out"),
        (["paper", "--out", out, "--json", str(tmp_path / "missing" / "s.json")], "--json"),
        (["paper", "--out", out, "--json", str(tmp_path)], "--json"),
        (["campaign", str(tmp_path / "nothere.toml")], "config"),
        (["campaign", str(tmp_path)], "config"),
        (["campaign", str(tmp_path / "float_runs.toml")], "campaign.runs"),
        (["campaign", str(tmp_path / "str_runs.toml")], "campaign.runs"),
        (["campaign", str(tmp_path / "table_list.toml")], "laws[1].kind"),
        (["campaign", str(tmp_path / "huge_int.toml")], "campaign.runs"),
        (["campaign", str(tmp_path / "huge_runs.toml")], "campaign.runs"),
        (["campaign", str(tmp_path / "sweeps.toml")], "scenarios[0]"),
        (["campaign", str(tmp_path / "big_bound.toml")], "delta_max"),
        (["campaign", str(tmp_path / "bad_toml.toml")], "valid TOML"),
        (["campaign", str(tmp_path / "latin1.toml")], "UTF-8"),
        (["campaign", str(good), "--out", str(afile)], "--out"),
        (["campaign", str(good), "--out", out, "--json", str(tmp_path / "no" / "x.json")], "--json"),
        (["campaign", str(good), "--workers", "0"], "--workers"),
        (["campaign", str(good), "--scheduler", "tcp://127.0.0.1:9", "--executor", "thread"], "--scheduler"),
        (["compare", "--runs", "0"], "--runs"),
        (["compare", "--runs", "2", "--steps", "50", "--out", str(afile)], "--out"),
        (["compare", "--runs", "2", "--steps", "50", "--seed", "-3"], "campaign.seed"),
        (["codegen", "--out", out, "--prefix", "main"], "prefix"),
        (["codegen", "--out", out, "--prefix", "math"], "prefix"),
        (["codegen", "--out", out, "--prefix", "x"], "prefix"),
        (["codegen", "--out", str(afile)], "out_dir"),
        (["codegen", "--out", out, "--json", str(tmp_path / "no" / "x.json")], "--json"),
        (["codegen", "--out", out, "--d", "0"], "d"),
        (["codegen", "--out", out, "--d", "100000000"], "d: expected at most 1000 basis functions"),
        (["codegen", "--out", out, "--d", "99999999999999999999"], "received 99999999999999999999"),
        (["codegen", "--out", out, "--what", "controller", "--basis", "linear:100000000"],
         "N: expected at most 1000 past outputs"),
        (["codegen", "--out", out, "--what", "controller", "--basis", "poly:100000:1000"],
         "degree: expected at most 1000 basis functions"),
        (["estimate", str(tmp_path / "none.csv"), "--out", out, "--basis", "linear:100000000"], "N: expected at most"),
        (["estimate", str(tmp_path / "none.csv"), "--out", out], "DATA.csv"),
        (["estimate", str(good), "--out", str(afile)], "--out"),
        (["nosuchcommand"], "invalid choice"),
    ]


def test_bad_invocations_exit_2_with_one_line(tmp_path, capsys):
    for argv, needle in _corpus(tmp_path):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own errors (usage line and the error)
            code = exc.code
        err = capsys.readouterr().err
        assert code == 2, (argv, err)
        assert "Traceback" not in err and needle in err, (argv, err)
        lines = [ln for ln in err.strip().splitlines() if not ln.startswith("usage:") and ln.startswith(" ") is False]
        assert len(lines) == 1, (argv, err)
    assert not (tmp_path / "o" / "fig1.png").exists()  # nothing computed for a bad output path


@pytest.fixture
def _peer():
    """A TCP server on loopback answering each connection with ``answer`` (None: never answering)."""
    import socket
    import threading

    servers = []

    def start(answer: bytes | None) -> str:
        srv = socket.socket()
        srv.bind(("127.0.0.1", 0))
        srv.listen()
        stop = threading.Event()

        def serve():
            while not stop.is_set():
                try:
                    conn, _ = srv.accept()
                except OSError:
                    return
                if answer is not None:
                    conn.sendall(answer)
                stop.wait(30)
                conn.close()

        threading.Thread(target=serve, daemon=True).start()
        servers.append((srv, stop))
        return f"tcp://127.0.0.1:{srv.getsockname()[1]}"

    yield start
    for srv, stop in servers:
        stop.set()
        srv.close()


@pytest.mark.parametrize("answer,why", [
    (None, "no Dask handshake within 1 s"),  # a peer that accepts and says nothing (an HTTP server waiting)
    (b"HTTP/1.0 400 Bad request\r\n\r\n", "an answer too long for a Dask handshake"),  # "HTTP/1.0" read as a length
    (b"\xff" * 64, "an answer too long for a Dask handshake"),
    (b"\x05\x00\x00\x00\x00\x00\x00\x00garbage", "an answer that is not a Dask handshake"),
])
def test_a_peer_that_is_not_a_dask_scheduler_is_refused_in_one_line(answer, why, _peer, tmp_path, capsys,
                                                                     monkeypatch):
    pytest.importorskip("distributed")
    from symadapt.campaign import runner

    monkeypatch.setattr(runner, "SCHEDULER_TIMEOUT", 1.0)
    address = _peer(answer)
    (tmp_path / "c.toml").write_text(BASE)
    code = main(["campaign", str(tmp_path / "c.toml"), "--scheduler", address, "--out", str(tmp_path / "o"),
                 "--no-plots", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert f"--scheduler: expected the address of a Dask scheduler answering within 1 s, received {address} " \
           f"({why}" in err, err
    assert "out of memory" not in err


def test_the_probe_accepts_a_real_scheduler():
    distributed = pytest.importorskip("distributed")
    from symadapt.campaign import _scheduler

    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        _scheduler.probe(cluster.scheduler_address, 5.0)
        _scheduler.probe(cluster.scheduler_address.removeprefix("tcp://"), 5.0)  # HOST:PORT
    _scheduler.probe("inproc://10.0.0.1/1/2", 0.1)  # other schemes: not probed


def test_dask_scheduler_unreachable_times_out(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    from symadapt.campaign import runner

    monkeypatch.setattr(runner, "SCHEDULER_TIMEOUT", 1.0)
    (tmp_path / "c.toml").write_text(BASE)
    code = main(["campaign", str(tmp_path / "c.toml"), "--scheduler", "tcp://127.0.0.1:9", "--out",
                 str(tmp_path / "o"), "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2 and "--scheduler: expected the address of a Dask scheduler answering within 1 s" in err
    assert "Traceback" not in err


# ---- names, paths, limits ------------------------------------------------------------------

@pytest.mark.parametrize("name,safe", [("../../escaped", "escaped"), ("/etc/passwd", "etc_passwd"),
                                       ("..", "campaign"), ("", "campaign"), ("a b/c", "a_b_c"),
                                       ("ok-1.2", "ok-1.2")])
def test_safe_names(name, safe):
    assert safe_name(name) == safe
    assert "/" not in safe_name(name) and not safe_name(name).startswith(".")


def test_writes_stay_inside_out(tmp_path):
    assert inside(tmp_path, tmp_path / "a.csv") == tmp_path / "a.csv"
    with pytest.raises(ValidationError, match="--out: expected files written inside"):
        inside(tmp_path, tmp_path / ".." / "x.csv")
    (tmp_path / "link").symlink_to("/tmp")
    with pytest.raises(ValidationError):
        inside(tmp_path, tmp_path / "link" / "x.csv")


def test_campaign_result_refuses_a_symlinked_output(tmp_path):
    from symadapt.campaign import result as R

    (tmp_path / "runs.csv").symlink_to(tmp_path.parent / "elsewhere.csv")
    with pytest.raises(ValidationError, match="out_dir: expected a directory whose output files stay inside"):
        R._inside(tmp_path, tmp_path / "runs.csv")


def test_escaping_name_lands_inside_build(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "c.toml").write_text(BASE.replace('name = "t"', 'name = "../../escaped"'))
    cfg_name = loads_config((tmp_path / "c.toml").read_text()).settings.name
    assert cfg_name == "../../escaped"
    from symadapt.cli import campaign as cli_campaign

    assert f"build/campaign/{safe_name(cfg_name)}" == "build/campaign/escaped"
    assert cli_campaign.TASKS_DIR == "tasks"


@pytest.mark.parametrize("text,key", [
    (_toml("runs = 100000\nsteps = 10000000"), "campaign.runs"),
    (_toml("runs = 100000000\nsteps = 1\ntrace_points = 1000"), "campaign.runs"),
    (_toml("runs = 64\nsteps = 10000000\nchunk_size = 64"), "campaign.chunk_size"),
    (_toml("seed = 9223372036854775808"), "campaign.seed"),
    (_toml(scenario="G = 1e200"), "scenarios[0].G"),
    (_toml(scenario="omega = [" + ", ".join(["1.0"] * (limits.MAX_SCENARIOS + 1)) + "]"), "scenarios[0]"),
    (_toml('name = "  "'), "campaign.name"),
])
def test_limits_at_load_time(text, key):
    with pytest.raises((ConfigError, ConfigTypeError), match=rf"^{key.replace('[', '.').replace(']', '.')}"):
        loads_config(text)


def test_type_errors_read_as_english():
    with pytest.raises(ConfigTypeError, match=r"campaign.runs: expected an integer, received 4.0"):
        loads_config(_toml("runs = 4.0"))
    with pytest.raises(ConfigTypeError, match=r"campaign.tail: expected a number, received 0.2"):
        loads_config(_toml('tail = "0.2"'))


# ---- codegen -------------------------------------------------------------------------------

@pytest.mark.parametrize("prefix,rule", [
    ("main", "not a generated file"), ("math", "standard header"), ("Stdio", "standard header"),
    ("x", "at least 2 characters"), ("strategy", "str, mem, wcs, is or to"), ("total", "str, mem, wcs, is or to"),
    ("sig", "SIG or LC_"), ("lc", "SIG or LC_"),
])
def test_colliding_prefixes_rejected(tmp_path, prefix, rule):
    with pytest.raises(ValidationError, match=f"prefix: expected .*{rule}"):
        cg.validate_prefix(prefix)
    assert not tmp_path.joinpath("main.c").exists()


@pytest.mark.parametrize("prefix", ["fw", "ctl", "sa", "law1", "symadapt", "ekf"])
def test_ordinary_prefixes_accepted(prefix):
    assert cg.validate_prefix(prefix) == prefix


def test_manifest_protects_foreign_files(tmp_path, capsys):
    (tmp_path / "Makefile").write_text("all:\n\techo mine\n")
    (tmp_path / "README.md").write_text("my notes\n")
    assert main(["codegen", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "Makefile, README.md" in err and "--force" in err and "Traceback" not in err
    assert (tmp_path / "Makefile").read_text() == "all:\n\techo mine\n" and not (tmp_path / "symadapt.c").exists()
    assert main(["codegen", "--out", str(tmp_path), "--force"]) == 0
    manifest = json.loads((tmp_path / cg.manifest.MANIFEST).read_text())
    assert {"Makefile", "README.md", "main.c", "symadapt.c", "symadapt.h", "symadapt.cmake"} <= set(manifest["files"])
    capsys.readouterr()
    assert main(["codegen", "--out", str(tmp_path), "--prefix", "law2"]) == 0  # our own files: overwritten
    assert "law2" in (tmp_path / "main.c").read_text()
    assert {"law2.c", "symadapt.c"} <= set(json.loads((tmp_path / cg.manifest.MANIFEST).read_text())["files"])


def test_generate_api_refuses_foreign_main_c(tmp_path):
    (tmp_path / "main.c").write_text("int main(void) { return 0; }\n")
    with pytest.raises(ValidationError, match="out_dir: .*received main.c"):
        cg.generate(tmp_path, prefix="ab")
    assert (tmp_path / "main.c").read_text() == "int main(void) { return 0; }\n"
    cg.generate(tmp_path, prefix="ab", force=True)
    assert "ab_step" in (tmp_path / "main.c").read_text()


@pytest.mark.parametrize("argv", [["check", "--json", "{afile}/x"], ["check", "--markdown", "{afile}/x.md"],
                                  ["check", "--json", "{tmp}"], ["falsify", "--json", "{tmp}/no/x.json"]])
def test_check_and_falsify_output_paths_are_checked_before_any_work(argv, tmp_path, capsys, monkeypatch):
    import proofs_checks
    from proofs_checks import falsifier

    def no_work(*a, **k):
        raise AssertionError("the work ran before the output path was checked")

    monkeypatch.setattr(proofs_checks, "run_all", no_work)
    monkeypatch.setattr(falsifier, "falsify", no_work)
    afile = tmp_path / "a_file"
    afile.write_text("x")
    assert main([a.format(afile=afile, tmp=tmp_path) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and argv[1] in err, err


@pytest.mark.parametrize("option", ["--box", "--G", "--eps", "--D"])
def test_falsify_bounds_above_1e100_give_one_line(option, capsys):
    assert main(["falsify", option, "1e308", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err == (f"symadapt falsify: {option.lstrip('-')}: expected a non-negative real number at most 1e+100, "
                   "received 1e+308\n"), err


def _cli_modules():
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    return [p for p in sorted((root / "symadapt" / "cli").glob("*.py")) if p.name != "__init__.py"] + sorted(
        (root / "proofs_checks").glob("cli*.py"))


def test_the_command_line_maps_errors_in_one_place():
    """Only ``symadapt.cli`` turns an error into a message and an exit status: a subcommand
    returns no 2 or 130 of its own, and a handler of what ``symadapt.cli`` handles (the typed
    errors, OSError, UnicodeError, MemoryError, KeyboardInterrupt, Exception) re-raises, as it
    is or as a typed error naming the option."""
    import ast
    import inspect

    from symadapt import errors

    handled = {n for n, o in vars(errors).items() if inspect.isclass(o) and issubclass(o, errors.SymadaptError)}
    handled |= {"OSError", "UnicodeError", "UnicodeDecodeError", "MemoryError", "KeyboardInterrupt", "Exception",
                "BaseException"}

    def names(node):
        if node is None:
            return {"BaseException"}
        items = node.elts if isinstance(node, ast.Tuple) else [node]
        return {i.attr if isinstance(i, ast.Attribute) else getattr(i, "id", "") for i in items}

    offenders, modules = [], _cli_modules()
    assert len(modules) >= 8
    for path in modules:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Return) and isinstance(node.value, ast.Constant) and node.value.value in (2, 130):
                offenders.append(f"{path.name}:{node.lineno} returns {node.value.value}")
            if isinstance(node, ast.ExceptHandler) and names(node.type) & handled:
                if not isinstance(node.body[-1], ast.Raise):
                    offenders.append(f"{path.name}:{node.lineno} handles {sorted(names(node.type) & handled)}")
    assert offenders == []


def test_an_option_refused_inside_a_subcommand_is_one_line(capsys):
    code = main(["falsify", "--caps", "1,x"])
    err = capsys.readouterr().err
    assert code == 2 and err == "symadapt falsify: --caps: expected a comma list of integers >= 1, received '1,x'\n"
