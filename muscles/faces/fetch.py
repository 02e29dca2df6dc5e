"""Getting a downloadable face's files: pinned URLs and sha256 sums, fetched with pooch into the user cache.

Why pooch: it downloads to a temporary name, checks the hash and only then moves the file into place, so a
cut connection never leaves half a file that looks like the real one. The environment variable
``FBA_STUDIO_DATA`` names a folder that already holds the files under their own names (a shared drive, a
machine without network): then nothing is downloaded, and a file there whose sum is wrong is refused
rather than replaced (it is not ours to overwrite).

The one downloadable face so far is ICT-FaceKit (USC Institute for Creative Technologies, MIT licence);
`muscles.faces.ict` turns its files into a face.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from codec.errors import FbaError

DATA_ENV = "FBA_STUDIO_DATA"
CACHE_NAME = "fba-studio"


class FetchError(FbaError):
    """A face's files cannot be had: missing and not downloadable, or a file whose checksum is wrong."""


@dataclass(frozen=True)
class Kit:
    """A downloadable face: where its files are, their sums, which are needed to make the face."""

    name: str
    title: str
    base_url: str
    files: dict[str, str]  # file name -> sha256
    required: tuple[str, ...]
    licence_file: str
    urls: dict[str, str]  # file name -> URL, where it is not base_url + name

    def url(self, file: str) -> str:
        return self.urls.get(file, self.base_url + file)


_ICT_COMMIT = "da5f95a607f5e6b37755b38d3385d7f2853732e5"
_ICT_ROOT = f"https://raw.githubusercontent.com/ICT-VGL/ICT-FaceKit/{_ICT_COMMIT}/"

#: ICT-FaceKit at a pinned commit (sums as in ../shared/fixtures/ict-facekit/README.md). The face needs the
#: neutral mesh and the vertex sets; the licence comes from the repository's root; the expression shapes
#: (53 in the kit; these five are the test fixtures) are fetched when asked for.
ICT = Kit(
    name="ict-facekit",
    title="ICT-FaceKit (USC Institute for Creative Technologies, MIT licence)",
    base_url=_ICT_ROOT + "FaceXModel/",
    files={
        "generic_neutral_mesh.obj": "eedbc2576d8e5ea57f55255b8f98263213a1efb5431d8bfceed1d7aef10271f9",
        "vertex_indices.json": "4f9b35306299980dd46bee4a6b79bb95dfae1953693b74b35a64f7febfd081a5",
        "LICENSE": "b20a78d8fc51657e14f3e00c8abb538d786ad00aa63210328c22565e583167e1",
        "jawOpen.obj": "8d84355e10f48b05550980cee385bcd426f4797090da76a20de0535bb2f99f4a",
        "mouthSmile_L.obj": "91794e73cef330f1c7d1f4541723544708536b39d5dd6ed35fd8f83f676b7af4",
        "eyeBlink_L.obj": "f5ed1c3072a400083b7d4f7f5cb3d73882b7ebb95c3232f957394db8cf7fe19e",
        "browInnerUp_L.obj": "81fb1625794ea36fb13303234ce06cef798acfdbc489077e22ae195a705bc92e",
        "mouthPucker.obj": "9929c31025667683809f70df7dce612f72e3acfc7f9e8acb939f6636509dbc5c",
    },
    required=("generic_neutral_mesh.obj", "vertex_indices.json", "LICENSE"),
    licence_file="LICENSE",
    urls={"LICENSE": _ICT_ROOT + "LICENSE"},
)
KITS: dict[str, Kit] = {ICT.name: ICT}


def cache_dir(kit: Kit) -> Path:
    """Where downloads go: the user cache folder (``~/.cache/fba-studio/ict-facekit`` on Linux)."""
    import pooch  # noqa: PLC0415

    return Path(pooch.os_cache(CACHE_NAME)) / kit.name


def data_dir(kit: Kit) -> Path:
    """The folder the kit's files are read from: ``$FBA_STUDIO_DATA`` when set, else the cache folder."""
    env = os.environ.get(DATA_ENV)
    return Path(env).expanduser() if env else cache_dir(kit)


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _check(kit: Kit, path: Path) -> None:
    want = kit.files[path.name]
    got = sha256(path)
    if got != want:
        fix = (f"replace it with {kit.url(path.name)}" if os.environ.get(DATA_ENV) else
               f"delete it and run: fba face get {kit.name}")  # fmt: skip
        raise FetchError(f"{path}: checksum wrong (sha256 {got[:12]}…, expected {want[:12]}…): the file is "
                         f"damaged or another version; {fix}")


def local_files(kit: Kit, names: "tuple[str, ...] | None" = None) -> dict[str, Path] | None:
    """The kit's files when all are already here (checked), else None; nothing is downloaded."""
    folder = data_dir(kit)
    paths = {n: folder / n for n in (names or kit.required)}
    if not all(p.is_file() for p in paths.values()):
        return None
    for p in paths.values():
        _check(kit, p)
    return paths


Progress = Callable[[str, int, int], None]  # (file, bytes so far, total bytes or 0) -> None


def fetch(kit: Kit, names: "tuple[str, ...] | None" = None, progress: Progress | None = None,
          cancelled: Callable[[], bool] | None = None) -> tuple[dict[str, Path], list[str]]:  # fmt: skip
    """The paths of the kit's files (default: the required ones) and the names of those just downloaded.

    Files already in the data folder are checked and used; missing ones are downloaded into the cache with
    pooch (hash checked before the file takes its name). Raises FetchError: a wrong checksum (naming the
    file), or a missing file that cannot be downloaded (one line: what is missing, and where to put it).
    ``progress`` is told of each file's bytes; ``cancelled`` returning True stops between blocks.
    """
    import pooch  # noqa: PLC0415

    names = tuple(names or kit.required)
    unknown = [n for n in names if n not in kit.files]
    if unknown:
        raise FetchError(f"{kit.name}: no file named {', '.join(unknown)} in the kit "
                         f"(files: {', '.join(kit.files)})")  # fmt: skip
    pooch.get_logger().setLevel("WARNING")  # our own messages say what happens, in one line
    from_env = bool(os.environ.get(DATA_ENV))
    folder = data_dir(kit)
    out: dict[str, Path] = {}
    got: list[str] = []
    for n in names:
        p = folder / n
        if p.is_file():
            _check(kit, p)
            out[n] = p
            continue
        if from_env:
            raise FetchError(f"{kit.name}: {n} is not in {folder} (${DATA_ENV}); put the kit's files there "
                             f"(from {kit.url(n)}) or unset {DATA_ENV} to download them")  # fmt: skip
        folder.mkdir(parents=True, exist_ok=True)
        try:
            path = pooch.retrieve(kit.url(n), known_hash=f"sha256:{kit.files[n]}", fname=n, path=folder,
                                  downloader=_downloader(n, progress, cancelled))  # fmt: skip
        except _Cancelled:
            raise FetchError(f"{kit.name}: download cancelled ({n} not fetched)") from None
        except ValueError as e:  # pooch: the downloaded file's hash differs
            if "hash" in str(e).lower():
                raise FetchError(f"{kit.url(n)}: the downloaded {n} has the wrong checksum; not kept") from None
            raise
        except Exception as e:  # noqa: BLE001  (requests/urllib raise many kinds; the user needs one line)
            raise FetchError(
                f"{kit.name}: {n} is missing and cannot be downloaded ({type(e).__name__}); put the kit's files "
                f"in {folder} or in a folder named by ${DATA_ENV} (from {kit.base_url})"
            ) from None
        out[n] = Path(path)
        got.append(n)
    return out, got


class _Cancelled(Exception):
    pass


def _downloader(name: str, progress: Progress | None, cancelled: Callable[[], bool] | None):
    """pooch's HTTP downloader, with our progress callback and a cancel check between chunks."""
    import pooch  # noqa: PLC0415

    if progress is None and cancelled is None:
        return pooch.HTTPDownloader(timeout=30)

    class _Bar:  # the tqdm-like object pooch's downloader drives
        def __init__(self) -> None:
            self.total = 0
            self.n = 0

        def update(self, k: int) -> None:
            self.n += k
            if cancelled is not None and cancelled():
                raise _Cancelled
            if progress is not None:
                progress(name, self.n, self.total)

        def reset(self) -> None:
            self.n = 0

        def close(self) -> None:
            pass

    return pooch.HTTPDownloader(progressbar=_Bar(), chunk_size=65536, timeout=30)


def licence_text(kit: Kit, paths: dict[str, Path]) -> str:
    """The kit's licence notice (shown on first download and in the face's info)."""
    p = paths.get(kit.licence_file)
    return p.read_text(encoding="utf-8").strip() if p is not None and p.is_file() else ""
