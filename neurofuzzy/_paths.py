"""Where things live: the built-in configs (the top-level ``configs/`` of an editable install),
and new run folders."""

from pathlib import Path, PurePosixPath, PureWindowsPath

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIG_DIR = REPO_ROOT / "configs"


def check_run_name(name: str) -> str:
    """``name`` if it is one folder name; ``ValueError`` for an empty name, ``.``, ``..``, an
    absolute path or a name with a path separator (``/`` or ``\\``), any of which would put the
    run folder outside ``runs_dir`` or not make a new one."""
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"a run name must be a non-empty folder name, got {name!r}")
    if (
        name in (".", "..")
        or PurePosixPath(name).is_absolute()
        or PureWindowsPath(name).is_absolute()
        or "/" in name
        or "\\" in name
    ):
        raise ValueError(
            f"a run name must be one folder name (no '/', '\\', '.' or '..'), got {name!r}; "
            "the runs folder says where run folders go"
        )
    return name


def new_run_dir(runs_dir: Path, name: str) -> Path:
    """Create and return ``runs_dir/name``, or ``name-2``, ``name-3`` ... when it exists (safe
    against two runs starting at once: the folder is claimed by ``mkdir``).

    Raises ``ValueError`` for a ``name`` that is not one folder name (``check_run_name``), and
    ``OSError`` where ``runs_dir`` cannot be created or written.
    """
    check_run_name(name)
    runs_dir = Path(runs_dir)
    runs_dir.mkdir(parents=True, exist_ok=True)
    candidate, n = runs_dir / name, 1
    while True:
        try:
            candidate.mkdir()  # a symbolic link of that name exists: FileExistsError, not followed
            return candidate
        except FileExistsError:
            n += 1
            candidate = runs_dir / f"{name}-{n}"


#: The file that marks a run folder whose run failed; it holds the error line.
FAILED = "FAILED"


def mark_failed(run_dir: Path, line: str) -> None:
    """Write ``FAILED`` with ``line`` into the run folder (where it can still be written)."""
    try:
        (Path(run_dir) / FAILED).write_text(line + "\n")
    except OSError:
        pass  # an unwritable folder keeps its error on the console only
