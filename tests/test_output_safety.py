"""Output folders (issue 10): a tool deletes only what it wrote, and never half-writes.

armgen.output is tested directly on small files: every refusal is one line
before any work; owners share a folder; --force writes beside other files and
never replaces them; a failure at any rename, SIGTERM during the commit, or
SIGKILL (then the next open) leaves the previous output byte for byte. A few
command-line runs show each writer goes through it: `sim report --out .` in a
clone, derive into a folder of templates, derive into a file, a link, below a
file or a read-only parent (refused before the derivation starts).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from armgen import output
from armgen.output import META, OutputError, OutputFolder, manifest_bytes

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
TWO_LINKS = """name: {name}
gravity: 9.81
links:
  - {{length: "1/2", mass: 1, com: "1/4", inertia: "1/48", damping: 0.5}}
  - {{length: "1/2", mass: 1, com: "1/4", inertia: "1/48", damping: 0.5}}
"""
# Not writable even for root (CI runs as root, so chmod cannot make a read-only folder).
READ_ONLY = Path("/sys")


def snapshot(folder: Path) -> dict:
    """Every entry below folder: file -> (bytes, mtime_ns), link -> its target, folder -> 'dir'."""
    found = {}
    for dirpath, dirnames, filenames in os.walk(folder):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            rel = str(p.relative_to(folder))
            if p.is_symlink():
                found[rel] = ("link", os.readlink(p))
            elif p.is_dir():
                found[rel] = "dir"
            else:
                found[rel] = (p.read_bytes(), p.stat().st_mtime_ns)
    return found


def files(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and META not in p.relative_to(folder).parts
    }


def write(folder, owner: str, contents: dict[str, str], force: bool = False) -> OutputFolder:
    f = OutputFolder(folder, owner, tool="test", force=force)
    with f.transaction() as tx:
        for rel, text in contents.items():
            tx.write_text(rel, text)
    return f


def stages(folder: Path) -> list[str]:
    meta = folder / META
    return sorted(p.name for p in meta.iterdir() if p.name.startswith("stage-")) if meta.is_dir() else []


def one_line(exc_info, path) -> str:
    message = str(exc_info.value)
    assert "\n" not in message and message.startswith(f"{path}: --out: "), message
    return message


# ------------------------------------------------------------------ refusals
def test_a_file_below_a_file_and_a_link_are_refused_in_one_line(tmp_path):
    """--out a file, below a file, a symlink (even with --force): one line, nothing created."""
    (tmp_path / "f.txt").write_text("user\n")
    (tmp_path / "real").mkdir()
    os.symlink(tmp_path / "real", tmp_path / "link")
    before = snapshot(tmp_path)
    for path, problem in (
        (tmp_path / "f.txt", "is a file"),
        (tmp_path / "f.txt" / "sub" / "out", "is a file"),
        (tmp_path / "link", "symbolic link"),
    ):
        for force in (False, True):
            with pytest.raises(OutputError) as err:
                OutputFolder(path, "a", tool="test", force=force)
            assert problem in one_line(err, path), str(err.value)
    assert snapshot(tmp_path) == before


def test_protected_folders_are_refused_unless_forced(tmp_path, monkeypatch):
    """/, the repository, the current directory, home, a parent of one, a git clone: refused without
    --force (before anything is read or written); with --force they open."""
    clone = tmp_path / "clone"
    (clone / ".git").mkdir(parents=True)
    cwd = tmp_path / "work" / "here"
    cwd.mkdir(parents=True)
    monkeypatch.chdir(cwd)
    cases = {
        Path("/"): "root folder",
        ROOT: "repository armgen runs from",
        Path("."): "current directory",
        tmp_path / "work": "parent of the current directory",
        Path.home(): "home directory",
        clone: "git repository",
    }
    for path, what in cases.items():
        with pytest.raises(OutputError) as err:
            OutputFolder(path, "a", tool="test")
        assert what in one_line(err, path) and "--force" in str(err.value), str(err.value)
    for path in (Path("."), clone):
        OutputFolder(path, "a", tool="test", force=True)
    assert sorted(p.name for p in clone.iterdir()) == [".git"] and not any(cwd.iterdir())


def test_a_folder_holding_files_no_manifest_lists_is_refused(tmp_path):
    """A non-empty foreign folder (a file, an empty subfolder, a link) is refused naming an entry; a folder
    holding only armgen's files (and Python caches) is not."""
    out = tmp_path / "out"
    write(out, "a", {"x.txt": "1", "sub/y.txt": "2"})
    (out / "sub" / "__pycache__").mkdir()
    OutputFolder(out, "b", tool="test")  # only a's files: another owner may join
    for extra in ("notes.txt", "sub/notes.txt", "empty/", "link"):
        target = out / extra
        if extra == "link":
            os.symlink(out / "x.txt", target)
        elif extra.endswith("/"):
            target.mkdir()
        else:
            target.write_text("user\n")
        with pytest.raises(OutputError) as err:
            OutputFolder(out, "a", tool="test")
        assert extra in one_line(err, out) and "--force" in str(err.value), str(err.value)
        OutputFolder(out, "a", tool="test", force=True)
        shutil.rmtree(target) if target.is_dir() and not target.is_symlink() else target.unlink()


def test_an_unwritable_folder_or_parent_is_refused_by_a_real_probe(tmp_path):
    """Writability is probed by creating a file (as root permission bits say nothing): a new folder under
    a read-only parent, or an existing read-only folder (with --force past its foreign entries)."""
    with pytest.raises(OutputError) as err:
        OutputFolder(READ_ONLY / "armgen-out", "a", tool="test")
    assert "cannot create it" in one_line(err, READ_ONLY / "armgen-out") and "not writable" in str(err.value)
    with pytest.raises(OutputError) as err:
        OutputFolder(READ_ONLY / "kernel", "a", tool="test", force=True)
    assert "is not writable" in one_line(err, READ_ONLY / "kernel")


# ----------------------------------------------------------------- ownership
def test_owners_share_a_folder_and_a_rewrite_leaves_the_others_files_alone(tmp_path):
    """Owner a rewrites (one file changed, one dropped): b's files keep their bytes and mtimes, the folder
    holding b's file stays, a's dropped file and its emptied folder go."""
    out = tmp_path / "out"
    write(out, "a", {"a1.txt": "a1", "sub/a2.txt": "a2", "only_a/a3.txt": "a3"})
    write(out, "b", {"b1.txt": "b1", "sub/b2.txt": "b2"})
    b_before = {rel: snapshot(out)[rel] for rel in ("b1.txt", "sub/b2.txt", f"{META}/b.json")}
    write(out, "a", {"a1.txt": "a1 changed"})
    after = snapshot(out)
    assert {rel: after[rel] for rel in b_before} == b_before, "b's files changed"
    assert files(out) == {"a1.txt": b"a1 changed", "b1.txt": b"b1", "sub/b2.txt": b"b2"}, files(out)
    assert not (out / "only_a").exists(), "a folder emptied by a's removed file was left"
    assert json.loads((out / META / "a.json").read_text())["files"].keys() == {"a1.txt"}


def test_another_owners_file_is_never_replaced_even_with_force(tmp_path):
    out = tmp_path / "out"
    write(out, "a", {"shared.txt": "a's"})
    before = snapshot(out)
    for force in (False, True):
        with pytest.raises(OutputError) as err:
            write(out, "b", {"b.txt": "b", "shared.txt": "b's"}, force=force)
        assert "shared.txt belongs to a" in one_line(err, out) and "nothing written" in str(err.value)
        assert snapshot(out) == before


def test_force_writes_beside_foreign_files_and_never_replaces_them(tmp_path):
    """--force: foreign files stay byte for byte; one with the new bytes is adopted (then owned); one with
    other bytes is refused naming it, and nothing is written."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("user\n")
    (out / "same.txt").write_text("generated\n")
    foreign = snapshot(out)
    write(out, "a", {"new.txt": "new\n", "same.txt": "generated\n"}, force=True)
    after = snapshot(out)
    assert {rel: after[rel] for rel in foreign} == foreign, "a foreign file was touched"
    assert sorted(json.loads((out / META / "a.json").read_text())["files"]) == ["new.txt", "same.txt"]
    (out / "other.txt").write_text("user's other\n")
    before = snapshot(out)
    with pytest.raises(OutputError) as err:
        write(out, "a", {"new.txt": "newer\n", "other.txt": "ours\n"}, force=True)
    assert "other.txt exists and no armgen manifest lists it" in one_line(err, out)
    assert snapshot(out) == before


def test_an_unchanged_rewrite_touches_nothing_and_the_manifest_is_deterministic(tmp_path):
    """Same bytes again: every mtime stays (make does not rebuild); the manifest is sorted JSON of sha256
    digests without timestamps, as an independent hashlib computation gives."""
    import hashlib

    out = tmp_path / "out"
    contents = {"z.txt": "last\n", "a/b.txt": "first\n"}
    write(out, "robot", contents)
    before = snapshot(out)
    time.sleep(0.01)
    write(out, "robot", contents)
    assert snapshot(out) == before, "an unchanged rewrite touched files"
    expected = {
        "format": 1,
        "owner": "robot",
        "tool": "test",
        "files": {"a/b.txt": hashlib.sha256(b"first\n").hexdigest(), "z.txt": hashlib.sha256(b"last\n").hexdigest()},
    }
    text = (out / META / "robot.json").read_text()
    assert json.loads(text) == expected and text == json.dumps(expected, indent=1) + "\n"
    assert manifest_bytes("robot", "test", dict(reversed(list(expected["files"].items())))) == text.encode()


def test_a_path_inside_the_folder_that_is_a_link_is_never_written_through(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    out = tmp_path / "out"
    write(out, "a", {"c/x.txt": "1"})
    shutil.rmtree(out / "c")
    os.symlink(outside, out / "c")
    with pytest.raises(OutputError) as err:
        write(out, "a", {"c/x.txt": "2"}, force=True)
    assert "c is a symbolic link" in one_line(err, out)
    assert not any(outside.iterdir()), "wrote through a link"


def test_a_manifest_naming_a_path_outside_the_folder_is_refused(tmp_path):
    out = tmp_path / "out"
    write(out, "a", {"x.txt": "1"})
    victim = tmp_path / "victim.txt"
    victim.write_text("keep\n")
    (out / META / "a.json").write_text(
        json.dumps({"format": 1, "owner": "a", "tool": "t", "files": {"../victim.txt": "0" * 64}})
    )
    with pytest.raises(OutputError) as err:
        write(out, "a", {"x.txt": "2"})
    assert "a.json: files:" in str(err.value) and "\n" not in str(err.value)
    assert victim.read_text() == "keep\n"


# ---------------------------------------------------------------- failures
def _previous(out: Path) -> dict:
    """A previous output of owner a beside a user's file; returns its snapshot."""
    write(
        out,
        "a",
        {"keep.txt": "same\n", "change.txt": "old\n", "sub/drop.txt": "dropped\n", "sub2/change2.txt": "old2\n"},
    )
    (out / "user.txt").write_text("user\n")
    return snapshot(out)


NEW = {"keep.txt": "same\n", "change.txt": "new\n", "sub2/change2.txt": "new2\n", "fresh/dir/add.txt": "added\n"}


@pytest.mark.parametrize("links", [True, False], ids=["hard-links", "copies"])
def test_a_permission_error_at_any_rename_leaves_the_previous_output_exactly(tmp_path, monkeypatch, links):
    """os.replace / os.rename raising PermissionError on the Nth call, for every N of the commit (with hard
    links for the backups, and with the copy used where links fail): the previous files, the manifest
    and the user's file stay byte for byte, no stage is left, the error is one line."""
    real = {"replace": os.replace, "rename": os.rename}
    calls = []

    def counting(name, fail_at):
        def call(*args, **kwargs):
            calls.append(name)
            if len(calls) == fail_at:
                raise PermissionError(13, "Permission denied", str(args[1]))
            return real[name](*args, **kwargs)

        return call

    def attempt(fail_at):
        calls.clear()
        with monkeypatch.context() as m:
            if not links:
                m.setattr(os, "link", lambda *a, **k: (_ for _ in ()).throw(OSError(1, "Operation not permitted")))
            folder = OutputFolder(out, "a", tool="test", force=True)
            with folder.transaction() as tx:
                for rel, text in NEW.items():
                    tx.write_text(rel, text)
                m.setattr(os, "replace", counting("replace", fail_at))
                m.setattr(os, "rename", counting("rename", fail_at))

    out = tmp_path / "count"
    _previous(out)
    attempt(fail_at=0)  # a clean run: how many renames a commit makes
    total = len(calls)
    assert total >= 6, calls
    assert files(out) == {**{k: v.encode() for k, v in NEW.items()}, "user.txt": b"user\n"}
    for n in range(1, total + 1):
        out = tmp_path / f"fail{n}"
        before = _previous(out)
        with pytest.raises(OutputError) as err:
            attempt(fail_at=n)
        assert "nothing was changed" in one_line(err, out), str(err.value)
        assert snapshot(out) == before, f"rename {n} of {total} ({calls[-1]}): the previous output changed"
        assert stages(out) == [], f"rename {n}: stage left behind"


def test_ctrl_c_just_after_any_rename_gives_the_previous_output_or_the_whole_new_one(tmp_path, monkeypatch):
    """KeyboardInterrupt right after the Nth rename has happened: before the manifest's rename (the commit
    point) the previous output comes back exactly; after it the new output is whole and the stage gone."""
    calls = []
    real = {"replace": os.replace, "rename": os.rename}

    def interrupting(name, after):
        def call(*args, **kwargs):
            result = real[name](*args, **kwargs)
            calls.append(name)
            if len(calls) == after:
                raise KeyboardInterrupt
            return result

        return call

    def attempt(out, after):
        calls.clear()
        with monkeypatch.context() as m:
            with OutputFolder(out, "a", tool="test", force=True).transaction() as tx:
                for rel, text in NEW.items():
                    tx.write_text(rel, text)
                m.setattr(os, "replace", interrupting("replace", after))
                m.setattr(os, "rename", interrupting("rename", after))

    _previous(tmp_path / "count")
    attempt(tmp_path / "count", after=0)
    total = len(calls)
    for n in range(1, total + 1):
        out = tmp_path / f"int{n}"
        before = _previous(out)
        with pytest.raises(KeyboardInterrupt):
            attempt(out, after=n)
        if n < total:
            assert snapshot(out) == before, f"interrupted after rename {n} of {total}: previous output changed"
        else:
            assert files(out) == {**{k: v.encode() for k, v in NEW.items()}, "user.txt": b"user\n"}, (
                "interrupted after the commit point: the committed output was rolled back"
            )
        assert stages(out) == [], f"rename {n}: stage left behind"


def test_an_exception_while_staging_writes_nothing_and_creates_no_folder(tmp_path):
    out = tmp_path / "new" / "out"
    folder = OutputFolder(out, "a", tool="test")
    with pytest.raises(RuntimeError):
        with folder.transaction() as tx:
            tx.write_text("x.txt", "1")
            raise RuntimeError("the tool failed")
    assert not (tmp_path / "new").exists(), "a failed first run left folders"
    prev = tmp_path / "prev"
    before = _previous(prev)
    with pytest.raises(KeyboardInterrupt):
        with OutputFolder(prev, "a", tool="test", force=True).transaction() as tx:
            tx.write_text("change.txt", "new\n")
            raise KeyboardInterrupt
    assert snapshot(prev) == before and stages(prev) == []


# A run of owner a writing NEW that blocks before its Nth rename of the commit (ready file written).
BLOCKING_RUN = r"""
import json, os, sys, time
from pathlib import Path
from armgen.output import OutputFolder
out, ready, block_at, new = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3]), json.loads(sys.argv[4])
calls = [0]
def hook(real):
    def call(*args, **kwargs):
        calls[0] += 1
        if calls[0] == block_at:
            ready.write_text("blocked")
            time.sleep(60)
        return real(*args, **kwargs)
    return call
with OutputFolder(out, "a", tool="test", force=True).transaction() as tx:
    for rel, text in new.items():
        tx.write_text(rel, text)
    os.replace, os.rename = hook(os.replace), hook(os.rename)
"""


def _start_blocked(tmp_path, out: Path, block_at: int) -> subprocess.Popen:
    ready = tmp_path / f"ready-{out.name}"
    proc = subprocess.Popen(
        [sys.executable, "-c", BLOCKING_RUN, str(out), str(ready), str(block_at), json.dumps(NEW)],
        env=ENV,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 30
    while not ready.exists():
        assert proc.poll() is None, f"the run ended before blocking: {proc.stderr.read()}"
        assert time.monotonic() < deadline, "the run never reached the commit"
        time.sleep(0.02)
    return proc


def test_sigterm_during_the_commit_rolls_back_and_leaves_no_stage(tmp_path):
    """SIGTERM while the commit has already replaced files: the previous output is back byte for byte, no
    stage, and the process still ends by SIGTERM."""
    out = tmp_path / "out"
    before = _previous(out)
    proc = _start_blocked(tmp_path, out, block_at=3)  # after the journal and the first renamed file
    assert snapshot(out) != before, "the run blocked before changing anything: the test proves nothing"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == -signal.SIGTERM, proc.stderr.read()
    assert snapshot(out) == before, "SIGTERM left a half-written output"
    assert stages(out) == []


def test_sigkill_mid_commit_is_rolled_back_by_the_next_open(tmp_path):
    """SIGKILL half-way through the commit leaves the stage and its journal; the next open of the folder
    restores the previous output exactly and removes the stage."""
    out = tmp_path / "out"
    before = _previous(out)
    proc = _start_blocked(tmp_path, out, block_at=4)
    proc.kill()
    proc.wait(timeout=30)
    assert snapshot(out) != before and len(stages(out)) == 1, "the kill did not interrupt a commit"
    OutputFolder(out, "a", tool="test", force=True)
    assert snapshot(out) == before, "the next open did not restore the previous output"
    assert stages(out) == []


def test_a_run_killed_after_its_manifest_was_written_is_finished_by_the_next_open(tmp_path, monkeypatch):
    """Past the commit point (manifest written) the next open completes the run instead: new files stay,
    the backups and the stage go, folders emptied by removed files go. A stage without journal (killed
    while staging) is removed."""
    out = tmp_path / "out"
    _previous(out)
    with monkeypatch.context() as m:
        m.setattr(output, "_finish", lambda *args: None)  # the process dies right after the commit point
        write(out, "a", NEW, force=True)
    assert len(stages(out)) == 1 and (out / "sub").exists()
    (out / META / "stage-killedwhilestaging" / "new").mkdir(parents=True)
    (out / META / "stage-killedwhilestaging" / "new" / "half.txt").write_text("half")
    OutputFolder(out, "a", tool="test", force=True)
    assert files(out) == {**{k: v.encode() for k, v in NEW.items()}, "user.txt": b"user\n"}
    assert stages(out) == [] and not (out / "sub").exists()


def test_a_live_runs_stage_is_not_taken_for_a_killed_one(tmp_path):
    out = tmp_path / "out"
    write(out, "a", {"x.txt": "1"})
    folder = OutputFolder(out, "a", tool="test")
    with folder.transaction() as tx:
        tx.write_text("x.txt", "2")
        OutputFolder(out, "b", tool="test")  # another run opens the folder meanwhile
        assert len(stages(out)) == 1, "the open removed a live run's stage"
    assert files(out) == {"x.txt": b"2"}


# ---------------------------------------------------------- remove, clean
def test_remove_and_make_clean_delete_only_the_manifests_files(tmp_path):
    """`python3 -m armgen.output remove` (standard library only, as `make clean` runs it) removes the
    owner's files and leaves a user's; `make clean` in a copy of the Makefile removes build/ and only
    the report's own files."""
    rep = tmp_path / "copy" / "report"
    write(rep, "sim-report", {"index.html": "x", "task/figure.png": "y"})
    write(rep, "other", {"other.txt": "z"})
    (rep / "mine.txt").write_text("user\n")
    copy = tmp_path / "copy"
    for name in ("Makefile", "requirements.lock", ".ci/apt-packages.txt", "firmware/build.mk"):
        (copy / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / name, copy / name)
    shutil.copytree(ROOT / "mk", copy / "mk")
    shutil.copytree(ROOT / "armgen", copy / "armgen", ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "build" / "c").mkdir(parents=True)
    proc = subprocess.run(
        ["make", "clean"],
        cwd=copy,
        capture_output=True,
        text=True,
        timeout=60,
        env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"},
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert not (copy / "build").exists()
    assert files(rep) == {"other.txt": b"z", "mine.txt": b"user\n"}, files(rep)
    proc = subprocess.run(
        ["python3", "-m", "armgen.output", "remove", str(rep)], cwd=copy, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0 and files(rep) == {"mine.txt": b"user\n"}, proc.stderr
    (rep / "mine.txt").unlink()
    subprocess.run(
        ["python3", "-m", "armgen.output", "remove", str(rep)], cwd=copy, check=True, timeout=60, capture_output=True
    )
    assert not rep.exists(), "an emptied report folder was left"


# ------------------------------------------------------------ command lines
def _one_error_line(proc, path) -> str:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith(f"error: {path}: "), (
        proc.returncode,
        proc.stderr,
    )
    assert "Traceback" not in proc.stderr
    return lines[0]


def test_sim_report_out_dot_in_a_clone_refuses_and_deletes_nothing(tmp_path):
    """The bug that deleted a whole clone: now one line, exit 2, before any simulation (no progress
    line printed), nothing touched."""
    clone = tmp_path / "clone"
    clone.mkdir()
    (clone / "README.md").write_text("mine\n")
    subprocess.run(["git", "init", "-q"], cwd=clone, check=True)
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "add", "."], cwd=clone, check=True)
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x"], cwd=clone, check=True)
    before = snapshot(clone)
    proc = subprocess.run(
        [sys.executable, "-m", "sim", "report", "--out", "."],
        cwd=clone,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "current directory" in _one_error_line(proc, ".") and proc.stdout == "", "simulated first"
    assert snapshot(clone) == before


def _robot(tmp_path, name="arm2") -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(TWO_LINKS.format(name=name))
    return path


def test_derive_into_a_folder_of_templates_refuses_and_with_force_keeps_them(tmp_path):
    """derive into a copy of templates/: refused in one line before the derivation, nothing deleted;
    with --force the code is written beside them and every template stays byte for byte."""
    out = tmp_path / "templates"
    shutil.copytree(ROOT / "templates", out)
    before = snapshot(out)
    cmd = [sys.executable, "-m", "derive", "--robot", str(_robot(tmp_path)), "--out", str(out)]
    t0 = time.monotonic()
    proc = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert "no armgen manifest lists" in _one_error_line(proc, out) and proc.stdout == ""
    assert time.monotonic() - t0 < 5, "refused only after the derivation"
    assert snapshot(out) == before
    proc = subprocess.run(cmd + ["--force"], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    after = snapshot(out)
    assert {rel: after[rel] for rel in before} == before, "a template changed or went"
    owned = json.loads((out / META / "derive-arm2.json").read_text())["files"]
    assert "c/arm2.c" in owned and set(owned) == set(after) - set(before) - {
        rel for rel in after if after[rel] == "dir" or rel.startswith(META)
    }


@pytest.fixture
def fast_derivation(monkeypatch):
    """generate() lowering only fk and mass_matrix: the pipeline is whole, the CSE short."""
    import dataclasses

    from derive.codegen import generate as generate_module

    lower_all = generate_module.lower_all

    def lower_some(module):
        keep = tuple(f for f in module.functions if f.name in ("fk", "mass_matrix"))
        lowered = lower_all(dataclasses.replace(module, functions=keep))
        object.__setattr__(module, "functions", keep)
        return lowered

    monkeypatch.setattr(generate_module, "lower_all", lower_some)
    return generate_module.generate


def test_a_second_robot_in_the_same_folder_leaves_the_first_ones_files_alone(tmp_path, fast_derivation):
    """Robot arm2b generated where arm2 is, then arm2 regenerated with other parameters: each owns
    its own files (CasADi functions under casadi/<robot>/), and neither run changes a byte or an
    mtime of the other robot's files."""
    from derive import load_robot

    out = tmp_path / "shared"
    fast_derivation(load_robot(_robot(tmp_path, "arm2")), out)
    first = snapshot(out)
    fast_derivation(load_robot(_robot(tmp_path, "arm2b")), out)
    both = snapshot(out)
    assert {rel: v for rel, v in both.items() if rel in first} == first, "arm2b's run changed arm2's files"
    owned = json.loads((out / META / "derive-arm2b.json").read_text())["files"]
    assert "casadi/arm2b/fk.casadi" in owned and "c/arm2b.c" in owned
    robot = _robot(tmp_path, "arm2")
    robot.write_text(robot.read_text().replace("mass: 1,", "mass: 3,"))
    fast_derivation(load_robot(robot), out)
    again = snapshot(out)
    theirs = set(json.loads((out / META / "derive-arm2b.json").read_text())["files"])
    assert {rel: again[rel] for rel in theirs} == {rel: both[rel] for rel in theirs}, (
        "regenerating arm2 changed arm2b's files"
    )
    assert again["c/arm2.c"] != both["c/arm2.c"], "arm2 was not regenerated with its new mass"


@pytest.mark.parametrize("case", ["file", "below a file", "symlink", "read-only parent"])
def test_derive_refuses_a_bad_out_in_one_line_before_the_derivation(tmp_path, monkeypatch, capsys, case):
    """--out a file / below a file / a symlink / under a read-only parent: exit 2, one line, and the
    derivation never starts."""
    import derive.__main__ as cli
    from derive.codegen import generate as generate_module

    def must_not_run(*args, **kwargs):
        raise AssertionError("the derivation started before --out was checked")

    monkeypatch.setattr(cli, "derive_model", must_not_run)
    monkeypatch.setattr(generate_module, "derive_model", must_not_run)
    (tmp_path / "f").write_text("user\n")
    (tmp_path / "d").mkdir()
    os.symlink(tmp_path / "d", tmp_path / "l")
    out = {
        "file": tmp_path / "f",
        "below a file": tmp_path / "f" / "out",
        "symlink": tmp_path / "l",
        "read-only parent": READ_ONLY / "armgen-out",
    }[case]
    assert cli.main(["--robot", str(_robot(tmp_path)), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.startswith(f"error: {out}: --out: ") and captured.err.count("\n") == 1, (
        captured
    )


def test_the_derive_command_line_refuses_a_file_fast_and_without_traceback(tmp_path):
    (tmp_path / "f").write_text("user\n")
    t0 = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "derive", "--out", str(tmp_path / "f")],
        cwd=ROOT,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert "is a file" in _one_error_line(proc, tmp_path / "f")
    assert time.monotonic() - t0 < 3, f"took {time.monotonic() - t0:.1f} s: the derivation ran first"


def test_the_other_writers_refuse_a_bad_folder_before_any_work(tmp_path, monkeypatch, capsys):
    """sim run and sim report (no simulation), firmware.record_inputs (no reading) and firmware.check (no
    QEMU run) with their folder below a file: exit 2 and one line each."""
    import firmware.check
    import firmware.record_inputs
    import sim.__main__
    import sim.report
    import sim.run

    def must_not_run(*args, **kwargs):
        raise AssertionError("work started before the output folder was checked")

    monkeypatch.setattr(sim.run, "simulate", must_not_run)
    monkeypatch.setattr(sim.report, "simulate", must_not_run)
    monkeypatch.setattr(firmware.check, "plugin_selftest", must_not_run)
    (tmp_path / "f").write_text("user\n")
    bad = tmp_path / "f" / "out"
    scenario = ROOT / "sim" / "scenarios" / "task10_observer_wall.yaml"
    runs = {
        "--out": [
            lambda: sim.__main__.main(["run", str(scenario), "--out", str(bad)]),
            lambda: sim.__main__.main(["report", "--out", str(bad)]),
            lambda: firmware.record_inputs.main(
                [
                    "--api",
                    str(tmp_path / "absent.json"),
                    "--scenario",
                    str(tmp_path / "absent.yaml"),
                    "--trajectory",
                    str(tmp_path / "absent.csv"),
                    "--out",
                    str(bad),
                ]
            ),
        ],
        "--build": [lambda: firmware.check.main(["--build", str(bad)])],
    }
    for option, mains in runs.items():
        for main in mains:
            assert main() == 2
            err = capsys.readouterr().err
            assert err.startswith(f"error: {bad}: {option}: ") and err.count("\n") == 1, err
    assert (tmp_path / "f").read_text() == "user\n"


def test_sim_build_copies_only_into_its_own_build_folder(tmp_path, capsys):
    """`python -m sim build --copy-to PATH` replaces the file at PATH: outside armgen's build folder it is
    refused in one line before any build, and a user's file there keeps its bytes; inside it, it copies."""
    import sim.__main__

    user = tmp_path / "mine.so"
    user.write_bytes(b"user's library\n")
    assert sim.__main__.main(["build", "--generated", str(ROOT / "generated"), "--copy-to", str(user)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {user}: --copy-to: must lie inside armgen's build folder") and err.count("\n") == 1
    assert user.read_bytes() == b"user's library\n"
    target = ROOT / "build" / "sim" / "test-copy" / "libsim_arm3.so"
    try:
        assert sim.__main__.main(["build", "--generated", str(ROOT / "generated"), "--copy-to", str(target)]) == 0
        assert target.read_bytes()[:4] == b"\x7fELF"
    finally:
        shutil.rmtree(target.parent, ignore_errors=True)


def test_firmware_command_builds_only_into_an_empty_or_its_own_folder(tmp_path, capsys):
    """`python -m firmware --build B` lets make write fixed names into B: a folder holding a user's files is
    refused in one line before any work (the file keeps its bytes); an empty one, or one this command
    marked as its own (.armgen/firmware-build.json), is taken."""
    import firmware.__main__ as fw

    user = tmp_path / "mine"
    user.mkdir()
    (user / "notes.txt").write_text("user\n")
    args = ["--robot", str(ROOT / "robots" / "planar3.yaml"), "--generated", str(ROOT / "generated")]
    assert fw.main([*args, "--build", str(user), "--print"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {user}: --build: holds files") and err.count("\n") == 1
    assert sorted(p.name for p in user.iterdir()) == ["notes.txt"]
    assert fw.main([*args, "--build", str(tmp_path / "new"), "--print"]) == 0
    assert not (tmp_path / "new").exists()  # --print writes nothing
    write(user, fw.BUILD_OWNER, {"make-command.txt": "make ...\n"}, force=True)
    assert fw.build_folder_problem(user) is None
