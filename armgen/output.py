"""Output folders: a tool replaces or removes only what it wrote, and all of it or nothing.

Every command that writes (derive, sim run, sim report, the firmware recorder
and check) writes through an OutputFolder:

- Ownership. ``<out>/.armgen/<owner>.json`` lists the files an owner wrote
  (relative path -> sha256; no timestamps, sorted, so a checked-in folder
  regenerates byte for byte). A run replaces or removes only the files its own
  manifest names, so several owners (robots, tools) share a folder. A new file
  where a file of another owner is, or where a file no manifest lists is
  (unless its bytes are the new bytes: then it is adopted), is refused.
- Checks before any work: the path is a folder or can be made one, is not a
  symbolic link, is not a protected folder (/, the repository armgen runs from,
  the current directory, home, a parent of one of them, a git repository) and
  holds nothing no manifest lists, and it is writable (probed by creating a
  file: as root, permission bits say nothing). ``force`` waives the protected
  and foreign-entries checks only; ``shared`` (a build folder, which holds
  other tools' files by design) waives the foreign-entries check.
- Transaction. New files are written into ``.armgen/stage-*/new`` (the same
  filesystem, so every rename is atomic). Commit: a journal of the planned
  renames; each changed file hard-linked into ``stage/old`` then replaced (an
  unchanged file is not touched: its mtime stays, so make does not rebuild),
  files no longer produced moved into ``stage/old``; then the manifest is
  replaced: that rename is the commit point. Any failure before it, an
  exception, a permission error half-way, SIGTERM or Ctrl-C, restores every
  file from the journal and removes the stage. A run killed outright (SIGKILL)
  leaves its stage; the next open of the folder rolls it back, or finishes it
  when its manifest was already written.
Crash safety is against killed processes, not power loss (nothing is fsynced).
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import hashlib
import itertools
import json
import os
import re
import shutil
import signal
import stat
import sys
import tempfile
import threading
from pathlib import Path, PurePosixPath
from typing import Any

from .paths import source_root

FORMAT = 1
META = ".armgen"  # the manifests and stages inside an output folder
PROBE_PREFIX = ".armgen-probe-"  # the writability probe (a run killed while probing may leave one)
CACHE_DIRS = frozenset({"__pycache__"})  # Python's caches of owned modules: neither ours nor foreign
REPO_ROOT = source_root()  # the repository, or the installed package's data
_OWNER = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,127}")
_SHOWN = 3  # foreign entries named in the refusal


class OutputError(Exception):
    """An output folder that must not or cannot be written; the message is one line: PATH: OPTION: PROBLEM."""


class Terminated(BaseException):
    """SIGTERM arrived during a transaction (a BaseException, as KeyboardInterrupt: nothing catches it by accident)."""

    def __init__(self, signum: int):
        super().__init__(f"signal {signum}")
        self.signum = signum


def manifest_bytes(owner: str, tool: str, files: dict[str, str]) -> bytes:
    doc = {"format": FORMAT, "owner": owner, "tool": tool, "files": dict(sorted(files.items()))}
    return (json.dumps(doc, indent=1) + "\n").encode("utf-8")


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _same_bytes(a: Path, b: Path) -> bool:
    if os.path.getsize(a) != os.path.getsize(b):
        return False
    with open(a, "rb") as fa, open(b, "rb") as fb:
        while True:
            x, y = fa.read(1 << 20), fb.read(1 << 20)
            if x != y:
                return False
            if not x:
                return True


def _safe_rel(rel) -> bool:
    """A manifest path that stays inside the folder and outside .armgen/."""
    if not isinstance(rel, str) or not rel or "\\" in rel or "\0" in rel:
        return False
    p = PurePosixPath(rel)
    return not p.is_absolute() and ".." not in p.parts and "." not in rel.split("/") and p.parts[0] != META


def read_manifests(folder: Path) -> dict[str, dict[str, str]]:
    """{owner: {relpath: sha256}} of every manifest in folder/.armgen (OutputError naming a bad one)."""
    meta = Path(folder) / META
    found: dict[str, dict[str, str]] = {}
    if not meta.is_dir():
        return found
    for path in sorted(meta.glob("*.json")):
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise OutputError(f"{path}: <file>: not a manifest armgen wrote: {exc}") from None
        files = doc.get("files") if isinstance(doc, dict) else None
        if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("owner") != path.stem:
            raise OutputError(f"{path}: format/owner: not a format-{FORMAT} manifest of owner {path.stem!r}")
        if not isinstance(files, dict) or not all(_safe_rel(k) and isinstance(v, str) for k, v in files.items()):
            raise OutputError(f"{path}: files: must map paths inside the folder to sha256 digests")
        found[path.stem] = files
    return found


@contextlib.contextmanager
def _flock(path: Path, blocking: bool = True):
    """An exclusive flock on a directory (released when the process dies, even by SIGKILL)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
    except BaseException:
        os.close(fd)
        raise
    try:
        yield
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_file(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` on success, remove it on failure."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; outputs are for everyone to read
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


class OutputFolder:
    """An output folder opened for one owner; every check is done here, before any work.

    ``with folder.transaction() as tx:`` then writes files into ``tx.root`` (or via
    ``tx.path(rel)`` / ``tx.write_text``); leaving the block commits them.
    """

    def __init__(
        self, path, owner: str, *, tool: str, force: bool = False, shared: bool = False, option: str = "--out"
    ):
        if not _OWNER.fullmatch(owner) or owner.startswith("stage-"):
            raise ValueError(f"invalid owner name {owner!r}")
        self.given = str(path)
        self.path = Path(os.path.abspath(path))  # not resolve(): a link given as the folder must show as one
        self.owner, self.tool, self.force, self.shared, self.option = owner, tool, force, shared, option
        self.meta = self.path / META
        self.manifest = self.meta / f"{owner}.json"
        self._check_kind()
        if not force:
            problem = self.protected()
            if problem:
                raise self.error(
                    f"{problem}; give a folder of its own (or --force to write there, beside what is there)"
                )
        self.previous: dict[str, str] = {}
        if self.path.is_dir():
            self._check_meta()
            try:
                recover(self.path)
            except (OSError, ValueError, KeyError) as exc:
                raise self.error(f"cannot undo an interrupted run in {META}/: {exc}") from None
            try:
                manifests = read_manifests(self.path)
                self.previous = manifests.get(owner, {})
                if not (force or shared):
                    self._check_foreign(manifests)
            except OSError as exc:
                raise self.error(f"cannot read it: {exc.strerror or exc}") from None
        self._check_writable()

    # ------------------------------------------------------------ checks
    def error(self, problem: str) -> OutputError:
        return OutputError(f"{self.given}: {self.option}: {problem}")

    def _check_kind(self) -> None:
        if os.path.islink(self.path):
            raise self.error("is a symbolic link; armgen writes only into real folders (give the folder it points to)")
        if self.path.exists() and not self.path.is_dir():
            raise self.error("is a file, not a folder")
        for parent in self.path.parents:
            if parent.exists():
                if not parent.is_dir():
                    raise self.error(f"{parent} is a file, not a folder")
                break

    def protected(self) -> str | None:
        """Why this folder must not be written without --force (None: it may be)."""
        real = self.path.resolve()
        if real == Path(real.anchor):
            return "is the root folder"
        places = [("the repository armgen runs from", REPO_ROOT), ("the home directory", Path.home())]
        with contextlib.suppress(OSError):  # the current directory may have been removed
            places.insert(0, ("the current directory", Path.cwd()))
        for what, place in places:
            place = place.resolve()
            if real == place:
                return f"is {what}"
            if real in place.parents:
                return f"is a parent of {what} ({place})"
        if (real / ".git").exists():
            return "is a git repository"
        return None

    def _check_meta(self) -> None:
        if os.path.lexists(self.meta) and (os.path.islink(self.meta) or not self.meta.is_dir()):
            raise self.error(f"{META} is not a folder (armgen keeps its manifests there)")

    def _check_foreign(self, manifests: dict[str, dict[str, str]]) -> None:
        owned = {rel for files in manifests.values() for rel in files}
        found = list(itertools.islice(foreign_entries(self.path, owned), _SHOWN + 1))
        if found:
            names = ", ".join(found[:_SHOWN]) + (", ..." if len(found) > _SHOWN else "")
            raise self.error(
                f"holds files no armgen manifest lists ({names}); give an empty folder or one "
                "armgen wrote (--force writes beside them and keeps them)"
            )

    def _check_writable(self) -> None:
        if not self.path.exists():
            parent = next(p for p in self.path.parents if p.exists())
            self._probe(parent, f"cannot create it: {parent} is not writable")
            return
        dirs = {self.path} | ({self.meta} if self.meta.is_dir() else set())
        for rel in self.previous:  # the folders holding our files: each is renamed into
            d = (self.path / rel).parent
            if d.is_dir() and not d.is_symlink():
                dirs.add(d)
        for d in sorted(dirs):
            where = "is" if d == self.path else f"{d.relative_to(self.path)}/ is"
            self._probe(d, f"{where} not writable")

    def _probe(self, directory: Path, problem: str) -> None:
        try:
            fd, name = tempfile.mkstemp(prefix=PROBE_PREFIX, dir=directory)
        except OSError as exc:
            raise self.error(f"{problem} ({exc.strerror or exc})") from None
        os.close(fd)
        os.unlink(name)

    # ------------------------------------------------------- operations
    def transaction(self) -> Transaction:
        return Transaction(self)

    def remove(self) -> int:
        """Remove every file of this owner's manifest (and the manifest); returns how many."""
        count = sum(os.path.isfile(self.path / rel) for rel in self.previous)
        if not self.path.is_dir():
            return 0
        with self.transaction():
            pass  # an empty transaction drops the owner's files
        return count


def foreign_entries(folder: Path, owned: set[str]):
    """Entries of folder no manifest lists, lazily (relative paths; a folder ends in '/'): files not
    owned, folders holding no owned file, links. .armgen/, __pycache__/ and probe files are skipped."""
    owned_dirs = {str(p) for rel in owned for p in PurePosixPath(rel).parents}

    def walk(directory: Path, prefix: str):
        with os.scandir(directory) as it:
            entries = sorted(it, key=lambda e: e.name)
        for e in entries:
            rel = prefix + e.name
            if (not prefix and e.name == META) or e.name.startswith(PROBE_PREFIX):
                continue
            if e.is_dir(follow_symlinks=False):
                if e.name in CACHE_DIRS:
                    continue
                if rel in owned_dirs:
                    yield from walk(Path(e.path), rel + "/")
                else:
                    yield rel + "/"
            elif rel not in owned:
                yield rel

    return walk(Path(folder), "")


# ---------------------------------------------------------------- journal
# A stage holds new/ (the files to move in), old/ (the files moved out, and the
# old manifest when it is dropped) and journal.json, written before the first
# rename: {"ops": [[kind, rel], ...], "mkdirs": [...], "manifest": sha256 or null,
# "owner": ...}. Each rename is atomic, so which ops ran is read off the stage.


def _op_done(stage: Path, kind: str, rel: str) -> bool:
    if kind == "remove":
        return os.path.lexists(stage / "old" / rel)
    return not os.path.lexists(stage / "new" / rel)


def _manifest_matches(folder: Path, journal: dict) -> bool:
    manifest = folder / META / f"{journal['owner']}.json"
    if journal["manifest"] is None:
        return not os.path.lexists(manifest)
    try:
        return hashlib.sha256(manifest.read_bytes()).hexdigest() == journal["manifest"]
    except OSError:
        return False


def _committed(folder: Path, stage: Path, journal: dict) -> bool:
    return all(_op_done(stage, k, r) for k, r in journal["ops"]) and _manifest_matches(folder, journal)


def _undo(folder: Path, stage: Path, journal: dict) -> None:
    """Put back every file the journal's ops moved, from what the stage holds now."""
    for kind, rel in reversed(journal["ops"]):
        new, old, target = stage / "new" / rel, stage / "old" / rel, folder / rel
        if kind == "add":
            if not os.path.lexists(new) and os.path.lexists(target):
                os.unlink(target)
        elif kind == "replace":
            if not os.path.lexists(new) and os.path.lexists(old):
                os.replace(old, target)
        elif os.path.lexists(old):  # remove
            os.replace(old, target)
    for d in reversed(journal["mkdirs"]):
        with contextlib.suppress(OSError):
            os.rmdir(folder / d)
    saved = stage / "old-manifest.json"
    manifest = folder / META / f"{journal['owner']}.json"
    if os.path.lexists(saved) and not os.path.lexists(manifest):
        os.replace(saved, manifest)


def _finish(folder: Path, stage: Path, journal: dict) -> None:
    """After the commit point: drop the backups, then folders emptied by removed files."""
    shutil.rmtree(stage)
    for kind, rel in journal["ops"]:
        if kind == "remove":
            _prune(folder, (folder / rel).parent)


def _prune(folder: Path, directory: Path) -> None:
    """rmdir directory and its parents while empty, never folder itself."""
    while directory != folder and folder in directory.parents:
        try:
            os.rmdir(directory)
        except OSError:
            return
        directory = directory.parent


def recover(folder) -> list[str]:
    """Roll back (or finish) transactions of killed runs in folder; returns what was done, one line each."""
    folder = Path(folder)
    meta = folder / META
    if not meta.is_dir() or meta.is_symlink():
        return []
    done = []
    with _flock(meta):
        for stage in sorted(meta.glob("stage-*")):
            if not stage.is_dir() or stage.is_symlink():
                continue
            with contextlib.ExitStack() as held:
                try:
                    held.enter_context(_flock(stage, blocking=False))
                except BlockingIOError:
                    continue  # a live run's stage
                journal_path = stage / "journal.json"
                if not journal_path.exists():  # killed while staging: nothing was moved yet
                    shutil.rmtree(stage)
                    done.append(f"{stage}: removed an unfinished stage")
                    continue
                journal = json.loads(journal_path.read_text(encoding="utf-8"))
                if _committed(folder, stage, journal):
                    _finish(folder, stage, journal)
                    done.append(f"{stage}: finished the interrupted commit of {journal['owner']}")
                else:
                    _undo(folder, stage, journal)
                    shutil.rmtree(stage)
                    done.append(f"{stage}: rolled back the interrupted commit of {journal['owner']}")
        if not any(meta.iterdir()):
            os.rmdir(meta)
    return done


# ------------------------------------------------------------ transaction
class Transaction:
    """Files staged under folder/.armgen/stage-*/new, committed on a clean exit, else discarded."""

    def __init__(self, folder: OutputFolder):
        self.folder = folder
        self.stage: Path | None = None
        self._created: list[Path] = []  # folders this run made (removed again on failure)
        self._defer = False  # during rollback and after the commit point
        self._pending: list[int] = []
        self._handlers: dict[int, Any] = {}
        self._pid = os.getpid()
        self._lock: Any = None
        self._keep_stage = False  # a committed stage, or one a failed rollback still needs

    @property
    def stage_dir(self) -> Path:
        """The open stage (only between __enter__ and the end of the transaction)."""
        if self.stage is None:
            raise RuntimeError("the transaction is not open")
        return self.stage

    @property
    def root(self) -> Path:
        return self.stage_dir / "new"

    def path(self, rel: str) -> Path:
        """Where to write rel (its folder is created)."""
        target = self.root / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        return target

    def write_text(self, rel: str, text: str) -> None:
        # newline="\n": byte-identical output on every platform.
        with open(self.path(rel), "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)

    def write_bytes(self, rel: str, data: bytes) -> None:
        with open(self.path(rel), "wb") as fh:
            fh.write(data)

    # ------------------------------------------------------------ signals
    def _on_signal(self, signum, frame):
        if os.getpid() != self._pid:  # a forked worker (e.g. a figure pool): die as by default
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        if self._defer:
            self._pending.append(signum)
            return
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(signum)

    def _install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in (signal.SIGTERM, signal.SIGINT):
            old = signal.getsignal(sig)
            if old in (None, signal.SIG_IGN) or (sig == signal.SIGINT and old is not signal.default_int_handler):
                continue
            self._handlers[sig] = old
            signal.signal(sig, self._on_signal)

    def _restore(self) -> None:
        for sig, old in self._handlers.items():
            signal.signal(sig, old)
        self._handlers.clear()

    # -------------------------------------------------------------- enter
    def __enter__(self) -> Transaction:
        f = self.folder
        self._install()
        try:
            for d in [*reversed(f.path.parents), f.path, f.meta]:
                if not d.exists():
                    os.mkdir(d)
                    self._created.append(d)
            f._check_meta()
            self.stage = Path(tempfile.mkdtemp(prefix="stage-", dir=f.meta))
            self._lock = _flock(self.stage)
            self._lock.__enter__()
            (self.stage / "new").mkdir()
            (self.stage / "old").mkdir()
        except BaseException as exc:
            self._defer = True
            self._discard()
            self._restore()
            if isinstance(exc, Terminated):
                signal.raise_signal(exc.signum)
            if isinstance(exc, OSError):
                raise f.error(f"cannot write it: {exc.strerror or exc}") from None
            raise
        return self

    def __exit__(self, exc_type, exc, tb):
        failure = exc
        try:
            if exc is None:
                self._commit()
            else:
                self._defer = True
                self._discard()
        except BaseException as err:
            failure = err
            raise
        finally:
            self._restore()
            signals = list(self._pending)
            if isinstance(failure, Terminated):
                signals.append(failure.signum)
            for sig in signals:  # now delivered to the handler the caller had
                signal.raise_signal(sig)
        return False

    # ----------------------------------------------------------- commit
    def _staged(self) -> dict[str, Path]:
        files = {}
        for dirpath, dirnames, filenames in os.walk(self.root):
            dirnames[:] = sorted(d for d in dirnames if d not in CACHE_DIRS)
            for name in filenames:
                p = Path(dirpath) / name
                if p.is_symlink() or not p.is_file():
                    raise self.folder.error(f"{p.relative_to(self.root)}: the tool staged a link, not a file")
                files[p.relative_to(self.root).as_posix()] = p
        return files

    def _walk_check(self, rel: str) -> str | None:
        """Why rel cannot be written inside the folder (a link or a file on its way), else None."""
        cur = self.folder.path
        parts = rel.split("/")
        for i, part in enumerate(parts):
            cur = cur / part
            try:
                st = os.lstat(cur)
            except FileNotFoundError:
                return None
            sub = "/".join(parts[: i + 1])
            if stat.S_ISLNK(st.st_mode):
                return f"{sub} is a symbolic link; armgen does not write through links"
            if i < len(parts) - 1 and not stat.S_ISDIR(st.st_mode):
                return f"{sub} is a file, not a folder"
            if i == len(parts) - 1 and not stat.S_ISREG(st.st_mode):
                return f"{sub} is a folder or special file, not a file"
        return None

    def _plan(self, staged: dict[str, Path], old: dict[str, str], others: dict[str, str]):
        f = self.folder
        ops, mkdirs = [], []
        for rel in sorted(staged):
            if rel in others:
                raise f.error(
                    f"{rel} belongs to {others[rel]} ({META}/{others[rel]}.json); "
                    f"{f.owner} does not replace another owner's file: nothing written"
                )
            problem = self._walk_check(rel)
            if problem:
                raise f.error(f"{problem}: nothing written")
            target = f.path / rel
            if os.path.lexists(target):
                same = _same_bytes(target, staged[rel])
                if rel not in old and not same:
                    raise f.error(
                        f"{rel} exists and no armgen manifest lists it; armgen never replaces a file "
                        "it did not write (move it away): nothing written"
                    )
                if not same:
                    ops.append(["replace", rel])
                continue  # unchanged, or a foreign file with these bytes: adopted
            ops.append(["add", rel])
            for parent in reversed(PurePosixPath(rel).parents[:-1]):
                d = str(parent)
                if d not in mkdirs and not os.path.lexists(f.path / d):
                    mkdirs.append(d)
        for rel in sorted(set(old) - set(staged)):
            if self._walk_check(rel) is None and os.path.isfile(f.path / rel):
                ops.append(["remove", rel])  # through a link, or no longer a file: left alone
        return ops, mkdirs

    def _apply(self, kind: str, rel: str) -> None:
        new, old, target = self.root / rel, self.stage_dir / "old" / rel, self.folder.path / rel
        if kind == "add":
            os.rename(new, target)
            return
        old.parent.mkdir(parents=True, exist_ok=True)
        if kind == "remove":
            os.rename(target, old)
            return
        try:  # replace: keep the old bytes, then one atomic rename
            os.link(target, old)
        except OSError:
            part = old.with_name(old.name + ".part")
            shutil.copy2(target, part)
            os.rename(part, old)
        os.replace(new, target)

    def _commit(self) -> None:
        f = self.folder
        try:
            with _flock(f.meta):  # one commit or recovery at a time in a folder
                self._commit_locked()
        except BaseException:
            if not self._keep_stage:
                self._defer = True
                self._discard()
            raise
        finally:
            self._unlock()

    def _commit_locked(self) -> None:
        f = self.folder
        manifests = read_manifests(f.path)
        old = manifests.get(f.owner, {})
        others = {rel: o for o, files in manifests.items() if o != f.owner for rel in files}
        staged = self._staged()
        ops, mkdirs = self._plan(staged, old, others)
        digests = {rel: _sha256(p) for rel, p in staged.items()}
        data = manifest_bytes(f.owner, f.tool, digests) if digests else None
        current = f.manifest.read_bytes() if f.manifest.exists() else None
        if not ops and data == current:  # nothing changed: nothing is touched
            self._defer = True
            self._discard()
            return
        journal = {
            "format": FORMAT,
            "owner": f.owner,
            "ops": ops,
            "mkdirs": mkdirs,
            "manifest": None if data is None else hashlib.sha256(data).hexdigest(),
        }
        where = "the journal"
        try:
            tmp = self.stage_dir / "journal.json.tmp"
            tmp.write_text(json.dumps(journal), encoding="utf-8")
            os.rename(tmp, self.stage_dir / "journal.json")
            for d in mkdirs:
                where = d
                os.mkdir(f.path / d)
            for kind, rel in ops:
                where = rel
                self._apply(kind, rel)
            where = f"{META}/{f.owner}.json"
            if data is None:
                if current is not None:
                    os.rename(f.manifest, self.stage_dir / "old-manifest.json")
            else:
                (self.stage_dir / "manifest.json").write_bytes(data)
                os.replace(self.stage_dir / "manifest.json", f.manifest)  # the commit point
        except BaseException as exc:
            self._defer = True
            if _committed(f.path, self.stage_dir, journal):  # the signal came just after the commit point
                self._finish(journal)
                raise
            try:
                _undo(f.path, self.stage_dir, journal)
            except OSError as undo_exc:
                self._keep_stage = True
                raise f.error(
                    f"{where}: {getattr(exc, 'strerror', None) or exc}, and the rollback failed "
                    f"({undo_exc.strerror or undo_exc}): the earlier files are in {self.stage}; "
                    "the next run on this folder restores them"
                ) from None
            self._discard()
            if isinstance(exc, OSError):
                raise f.error(f"cannot write {where}: {exc.strerror or exc}; nothing was changed") from None
            raise
        self._defer = True  # committed: from here on only cleaning up
        self._finish(journal)

    def _finish(self, journal: dict) -> None:
        self._keep_stage = True  # committed: never discarded, at worst finished by recover()
        with contextlib.suppress(OSError):
            _finish(self.folder.path, self.stage_dir, journal)

    # ---------------------------------------------------------- cleanup
    def _unlock(self) -> None:
        if self._lock is not None:
            self._lock.__exit__(None, None, None)
            self._lock = None

    def _discard(self) -> None:
        """Remove the stage and every folder this run created (none holds anything else)."""
        if self.stage is not None:
            shutil.rmtree(self.stage, ignore_errors=True)
        self._unlock()
        for d in reversed(self._created):
            with contextlib.suppress(OSError):
                os.rmdir(d)
        meta = self.folder.meta
        with contextlib.suppress(OSError):
            if meta.is_dir() and not any(meta.iterdir()):
                os.rmdir(meta)


# -------------------------------------------------------------------- CLI
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m armgen.output",
        description="Remove the files armgen wrote into a folder (per its manifests); everything else stays.",
    )
    sub = ap.add_subparsers(dest="command", required=True)
    rm = sub.add_parser("remove", help="remove the files the manifests in DIR list")
    rm.add_argument("folder", metavar="DIR")
    rm.add_argument("--owner", action="append", help="only this owner's files (repeatable; default: every owner)")
    args = ap.parse_args(argv)
    path = Path(args.folder)
    try:
        if not os.path.lexists(path):
            return 0
        probe = OutputFolder(path, "armgen-remove", tool="python -m armgen.output", force=True, option="DIR")
        owners = args.owner or sorted(read_manifests(probe.path))
        for owner in owners:
            count = OutputFolder(path, owner, tool="python -m armgen.output", force=True, option="DIR").remove()
            print(f"{path}: removed {count} files of {owner}")
    except (OutputError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not path.is_dir():
        return 0
    with contextlib.suppress(OSError):  # emptied: the folder goes too (an empty .armgen/ with it)
        if os.path.isdir(path / META):
            os.rmdir(path / META)
        if not probe.protected():
            os.rmdir(path)
    left = sorted(set(os.listdir(path)) - {META}) if path.is_dir() else []
    if left:
        print(f"{path}: kept {len(left)} entries {', '.join(owners) or 'armgen'} did not write")
    return 0


if __name__ == "__main__":
    sys.exit(main())
