"""The artifact store: one NetCDF file per artifact, written atomically, with provenance.

Every artifact carries the same flat string attributes so that a reader (or a reviewer) can tell
which rule, parameters, inputs and code produced it. ``created_utc`` is the only volatile one:
content comparisons ignore it (:func:`content_equal`).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import xarray as xr

from motorloop import __version__
from motorloop.errors import InputError

PROVENANCE_ATTRS = (
    "motorloop_version",
    "code_version",
    "params_sha256",
    "inputs_sha256",
    "rule",
    "created_utc",
)
VOLATILE_ATTRS = ("created_utc",)
# Variables and checkpoint keys that time the run (e.g. each training batch's wall time):
# measurements, not results, so no content hash or comparison depends on them.
TIMINGS = ("wall_s",)


class ArtifactError(InputError):
    """An artifact file is missing, unreadable or does not follow its schema."""

    def __init__(self, path, problem: str, field: str = "artifact"):
        super().__init__(path, field, problem)


def sha256_of_params(params: Mapping | None) -> str:
    """Hash a JSON-serialisable parameter mapping independently of key order."""
    text = json.dumps(params or {}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def sha256_of_files(paths: Iterable[str | os.PathLike]) -> str:
    """Hash the contents of input files, in the given order.

    NetCDF artifacts and torch checkpoints (``.pt``) are hashed by content, without their
    volatile parts (:data:`VOLATILE_ATTRS`, :data:`TIMINGS`): an upstream rule that reruns and
    writes the same results then leaves the ``inputs_sha256`` of everything downstream
    unchanged. Any other file is hashed by its bytes.
    """
    digest = hashlib.sha256()
    for path in paths:
        suffix = Path(path).suffix
        if suffix == ".nc":
            with xr.open_dataset(path, engine="h5netcdf") as ds:
                _hash_dataset(digest, ds)
        elif suffix == ".pt":
            import torch  # only checkpoints need it; the Snakefile imports this module

            _hash_value(digest, torch.load(path, map_location="cpu", weights_only=True))
        else:
            with open(path, "rb") as handle:
                for block in iter(lambda: handle.read(1 << 20), b""):
                    digest.update(block)
    return digest.hexdigest()


def _hash_dataset(digest, ds: xr.Dataset) -> None:
    attrs = {k: v for k, v in ds.attrs.items() if k not in VOLATILE_ATTRS}
    digest.update(json.dumps(attrs, sort_keys=True, default=str).encode())
    for name in sorted(map(str, ds.variables)):
        if name in TIMINGS:
            continue
        var = ds[name]
        digest.update(json.dumps([name, var.dims, var.attrs], sort_keys=True,
                                 default=str).encode())
        _hash_array(digest, var.values)


def _hash_array(digest, values: np.ndarray) -> None:
    values = np.asarray(values)
    digest.update(f"{values.dtype.str}{values.shape}".encode())
    if values.dtype.kind in "OUS":
        digest.update("\x00".join(map(str, values.ravel())).encode())
    else:
        digest.update(np.ascontiguousarray(values).tobytes())


def _hash_value(digest, value) -> None:
    """Hash a checkpoint's nested dicts, lists and tensors (``torch.save``'s archive is not
    byte-stable, its tensors are)."""
    if isinstance(value, Mapping):
        for key in sorted(value, key=str):
            if key not in TIMINGS:
                digest.update(f"<{key}>".encode())
                _hash_value(digest, value[key])
    elif isinstance(value, (list, tuple)):
        digest.update(f"[{len(value)}]".encode())
        for item in value:
            _hash_value(digest, item)
    elif hasattr(value, "detach"):  # a tensor: its bytes, whatever the dtype
        import torch

        digest.update(f"{value.dtype}{tuple(value.shape)}".encode())
        flat = value.detach().cpu().contiguous().reshape(-1)
        digest.update(flat.view(torch.uint8).numpy().tobytes())
    elif isinstance(value, np.ndarray):
        _hash_array(digest, value)
    else:
        digest.update(f"{type(value).__name__}:{value!r}".encode())


def provenance(
    rule: str,
    params: Mapping | None = None,
    inputs: Iterable[str | os.PathLike] = (),
    code_version: str = "",
) -> dict[str, str]:
    """Build the provenance attributes of an artifact."""
    return {
        "motorloop_version": __version__,
        "code_version": code_version,
        "params_sha256": sha256_of_params(params),
        "inputs_sha256": sha256_of_files(inputs),
        "rule": rule,
        "created_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }


def write_artifact(ds: xr.Dataset | xr.DataArray, path: str | os.PathLike, attrs: Mapping) -> Path:
    """Write ``ds`` to ``path`` as NetCDF4 (h5netcdf) atomically, with provenance ``attrs``.

    The file is written to a temporary name in the target folder and renamed into place, so a
    crash never leaves a half-written artifact under the final name.
    """
    path = Path(path)
    missing = [key for key in PROVENANCE_ATTRS if key not in attrs]
    if missing:
        raise ArtifactError(path, f"provenance attributes missing: {', '.join(missing)}")
    if isinstance(ds, xr.DataArray):
        ds = ds.to_dataset(name=ds.name or "data")
    ds = ds.copy()
    ds.attrs.update({key: str(value) for key, value in attrs.items()})
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes the file private; artifacts are shared
    try:
        ds.to_netcdf(tmp, engine="h5netcdf", invalid_netcdf=False)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_table(ds: xr.Dataset, csv_path: str | os.PathLike, nc_path: str | os.PathLike,
                attrs: Mapping) -> None:
    """Write a results table twice: tidy CSV (one row per coordinate combination) and NetCDF."""
    write_artifact(ds, nc_path, attrs)
    csv_path = Path(csv_path)
    tmp = csv_path.with_name(f".{csv_path.name}.tmp")
    ds.to_dataframe().reset_index().to_csv(tmp, index=False, float_format="%.6g")
    os.replace(tmp, csv_path)


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write a small text result (e.g. a reStructuredText fragment that a report caption
    includes) atomically: temporary file in the same folder, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def read_artifact(
    path: str | os.PathLike,
    dims: Mapping[str, Iterable[str]] | None = None,
    attrs: Iterable[str] = (),
) -> xr.Dataset:
    """Load an artifact and check its schema.

    Parameters
    ----------
    path
        NetCDF file written by :func:`write_artifact`.
    dims
        Variable name -> the dims that variable must have, in order.
    attrs
        Dataset attributes that must be present besides the provenance ones.

    Raises
    ------
    ArtifactError
        Naming the file and what is wrong.
    """
    path = Path(path)
    if not path.is_file():
        raise ArtifactError(path, "file not found")
    try:
        ds = xr.load_dataset(path, engine="h5netcdf")
    except Exception as exc:  # h5py raises several types for unreadable files
        raise ArtifactError(path, f"not a readable NetCDF artifact ({exc})") from exc
    for key in (*PROVENANCE_ATTRS, *attrs):
        if key not in ds.attrs:
            raise ArtifactError(path, "missing", field=f"attribute {key}")
    for name, expected in (dims or {}).items():
        if name not in ds:
            raise ArtifactError(path, "missing", field=f"variable {name}")
        if tuple(ds[name].dims) != tuple(expected):
            raise ArtifactError(
                path, f"dims {ds[name].dims}, expected {tuple(expected)}", field=f"variable {name}"
            )
    return ds


def _same_attrs(a: dict, b: dict) -> bool:
    """Attributes equal key by key; a NaN equals a NaN (an unset number, e.g. no round)."""
    if a.keys() != b.keys():
        return False
    for key, value in a.items():
        x, y = np.asarray(value), np.asarray(b[key])
        numeric = np.issubdtype(x.dtype, np.number) and np.issubdtype(y.dtype, np.number)
        if x.shape != y.shape or not np.array_equal(x, y, equal_nan=numeric):
            return False
    return True


def content_equal(a: xr.Dataset, b: xr.Dataset, rtol: float = 0.0, atol: float = 0.0) -> bool:
    """Whether two artifacts are equal in content, ignoring volatile attributes.

    With zero tolerances the data must be identical (exact for numpy/scipy stages); torch stages
    are compared with a stated tolerance.
    """
    strip = {key: "" for key in VOLATILE_ATTRS}
    a2, b2 = a.copy(), b.copy()
    a2.attrs.update(strip)
    b2.attrs.update(strip)
    if not _same_attrs(a2.attrs, b2.attrs) or set(a2.variables) != set(b2.variables):
        return False
    for name in a2.variables:
        va, vb = a2[name], b2[name]
        if va.dims != vb.dims or not _same_attrs(va.attrs, vb.attrs):
            return False
        if np.issubdtype(va.dtype, np.number) and (rtol or atol):
            if not np.allclose(va.values, vb.values, rtol=rtol, atol=atol, equal_nan=True):
                return False
        elif not va.equals(vb):
            return False
    return True
